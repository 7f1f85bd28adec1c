"""The virtual-bus shortcut delivers what python-can's own send/recv deliver."""

from __future__ import annotations

import itertools
import threading

import can
import pytest

from mcaframe.modules.can.frames import new_frame
from mcaframe.modules.can.virtual_link import is_plain_virtual, poller, sender

_channels = itertools.count(1)
FIELDS = ("arbitration_id", "is_extended_id", "is_remote_frame", "is_error_frame", "channel",
          "dlc", "data", "is_fd", "is_rx", "bitrate_switch", "error_state_indicator")


@pytest.fixture
def buses():
    channel = f"test-virtual-link-{next(_channels)}"
    opened = [can.Bus(interface="virtual", channel=channel) for _ in range(3)]
    yield opened
    for bus in opened:
        bus.shutdown()


def test_every_other_receiver_gets_the_frame_python_can_would_give(buses):
    tx, rx, sniffer = buses
    data = bytes(range(24))
    tx.send(new_frame(0x201, data, 0.0, True))  # python-can's own path, for reference
    reference = [rx.recv(0.0), sniffer.recv(0.0)]
    assert sender(tx)(0x201, data, 0.0, True) is None  # only the receivers' copies were made
    poll_rx, poll_sniffer = poller(rx), poller(sniffer)
    got = [poll_rx(), poll_sniffer()]
    for ref, frame in zip(reference, got, strict=True):
        for field in FIELDS:
            assert getattr(frame, field) == getattr(ref, field), field
        assert frame.data is not ref.data and isinstance(frame, can.Message)
    assert got[0] is not got[1]  # one copy per receiver
    assert poller(tx)() is None  # the sender does not hear itself
    assert poll_rx() is None and rx.recv(0.0) is None


def test_order_is_kept_and_mixes_with_the_generic_path(buses):
    tx, rx, _ = buses
    send = sender(tx)
    send(0x080, b"\x01\x00", 0.0, False)
    tx.send(new_frame(0x081, b"\x02\x00"))
    send(0x082, b"\x03\x00", 0.0, False)
    poll = poller(rx)
    assert [poll().arbitration_id, rx.recv(0.0).arbitration_id, poll().arbitration_id] == \
        [0x080, 0x081, 0x082]


def test_closed_bus_raises_like_python_can(buses):
    tx, rx, _ = buses
    send, poll = sender(tx), poller(rx)
    tx.shutdown()
    rx.shutdown()
    with pytest.raises(can.CanOperationError):
        send(0x080, b"\x00\x00", 0.0, False)
    with pytest.raises(can.CanOperationError):
        poll()


def test_filters_are_honoured(buses):
    tx, rx, _ = buses
    rx.set_filters([{"can_id": 0x180, "can_mask": 0x780}])
    send, poll = sender(tx), poller(rx)
    send(0x080, b"\x00\x00", 0.0, False)
    assert poll() is None  # filtered out, as rx.recv(0.0) does
    send(0x181, bytes(8), 0.0, False)
    assert poll().arbitration_id == 0x181


def test_a_receiver_blocked_in_recv_is_woken(buses):
    tx, rx, _ = buses
    received = []
    waiting = threading.Thread(target=lambda: received.append(rx.recv(5.0)))
    waiting.start()
    for _ in range(5000):  # until it really waits (bounded)
        if rx.queue.not_empty._waiters:
            break
        threading.Event().wait(0.001)
    sender(tx)(0x201, bytes(8), 0.0, False)
    waiting.join(5.0)
    assert received and received[0] is not None and received[0].arbitration_id == 0x201


def test_other_buses_use_their_own_send_and_recv(buses):
    class Recording(can.interfaces.virtual.VirtualBus):
        pass

    tx = buses[0]
    assert is_plain_virtual(tx)
    other = Recording(channel=tx.channel_id)
    try:
        assert not is_plain_virtual(other)
        frame = sender(other)(0x201, bytes(8), 1.5, False)
        assert frame is not None and frame.timestamp == 1.5  # built and sent by other.send
        assert poller(tx)().arbitration_id == 0x201
    finally:
        other.shutdown()

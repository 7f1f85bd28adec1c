"""What the PC and the simulated boards both need to know about one joint.

One immutable description serves both sides (pinocchio's Model/Data split): the driver uses the
board, slot and limits to route frames and judge replies as plausible; the simulated board
uses the same limits and the dynamic parameters to integrate the joint.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .protocol import MAX_SLOTS, ProtocolError, check_node, check_slot


@dataclass(frozen=True)
class JointSpec:
    """One joint: CAN routing (board node, slot in the board's frames), limits, and the
    simulated board's joint model.

    Units: rad, rad/s, Nm, A, kg m^2. `current_limit` is the continuous current the board
    tolerates for `overcurrent_time` seconds before it brakes (peak current is
    torque_limit / torque_constant); None means half the peak.
    """

    name: str
    board: int
    slot: int
    lower: float = -2.5
    upper: float = 2.5
    velocity_limit: float = 1.5
    torque_limit: float = 30.0
    torque_constant: float = 3.0
    current_limit: float | None = None
    overcurrent_time: float = 0.05
    inertia: float = 0.02
    viscous: float = 0.2
    coulomb: float = 0.5
    position_gain: float = 30.0  # board's position loop, 1/s
    velocity_gain: float = 300.0  # board's velocity loop, 1/s

    def __post_init__(self) -> None:
        if not self.name.isidentifier() or self.name != self.name.lower():
            raise ProtocolError(f"joint name {self.name!r} must be a lowercase identifier")
        check_node(self.board)
        check_slot(self.slot)
        if not self.lower < self.upper:
            raise ProtocolError(f"joint '{self.name}': lower {self.lower} >= upper {self.upper}")
        for attribute in ("velocity_limit", "torque_limit", "torque_constant", "inertia"):
            if not getattr(self, attribute) > 0:
                raise ProtocolError(f"joint '{self.name}': {attribute} must be > 0")

    @property
    def peak_current(self) -> float:
        return self.torque_limit / self.torque_constant

    @property
    def continuous_current(self) -> float:
        return 0.5 * self.peak_current if self.current_limit is None else self.current_limit

    def plausible_bounds(self) -> tuple[float, float, float, float]:
        """(lowest, highest position, largest |velocity|, largest |current|) a healthy board
        reports for this joint; anything outside is corruption or a wrong frame."""
        margin = 0.2 + 0.05 * (self.upper - self.lower)
        return (self.lower - margin, self.upper + margin, 1.5 * self.velocity_limit + 0.1,
                1.5 * self.peak_current + 0.1)

    def plausible(self, position: float, velocity: float, current: float) -> bool:
        low, high, v_max, i_max = self.plausible_bounds()
        return low <= position <= high and abs(velocity) <= v_max and abs(current) <= i_max


def joint_layout(
    names: Sequence[str],
    joints_per_board: int = 3,
    *,
    first_board: int = 1,
    **limits,
) -> list[JointSpec]:
    """JointSpecs for `names`, `joints_per_board` joints per board on consecutive nodes.

    `limits` are JointSpec fields applied to every joint; adjust single joints afterwards with
    dataclasses.replace.
    """
    if not 1 <= joints_per_board <= MAX_SLOTS:
        raise ProtocolError(f"joints_per_board must be 1..{MAX_SLOTS}, got {joints_per_board}")
    if len(set(names)) != len(names):
        raise ProtocolError(f"duplicate joint names in {list(names)}")
    return [
        JointSpec(
            name=name,
            board=first_board + index // joints_per_board,
            slot=index % joints_per_board,
            **limits,
        )
        for index, name in enumerate(names)
    ]


def check_layout(joints: Sequence[JointSpec]) -> None:
    """Names unique on one bus; each board's slots unique and dense (0..n-1, the frame)."""
    if not joints:
        raise ProtocolError("a bus needs at least one joint")
    seen_names: set[str] = set()
    slots: dict[int, dict[int, str]] = {}
    for joint in joints:
        if joint.name in seen_names:
            raise ProtocolError(f"joint name '{joint.name}' used twice on one bus")
        seen_names.add(joint.name)
        board = slots.setdefault(joint.board, {})
        if joint.slot in board:
            raise ProtocolError(
                f"joints '{board[joint.slot]}' and '{joint.name}' share slot {joint.slot} of "
                f"board {joint.board}"
            )
        board[joint.slot] = joint.name
    for node, board in slots.items():
        if sorted(board) != list(range(len(board))):
            raise ProtocolError(
                f"board {node}: slots {sorted(board)} must be 0..{len(board) - 1} without gaps"
            )


def board_joints(joints: Sequence[JointSpec]) -> dict[int, list[int]]:
    """node -> indices into `joints` in slot order: how a board's frame maps to joints."""
    out: dict[int, list[int]] = {}
    for index, joint in enumerate(joints):
        out.setdefault(joint.board, []).append(index)
    return {node: sorted(indices, key=lambda i: joints[i].slot)
            for node, indices in sorted(out.items())}

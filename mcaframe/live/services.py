"""Operator services: JSON requests a Foxglove Service Call panel sends to a running plan.

- `/mcaframe/net/event` `{"event": NAME, "net": PATH?}`: post an event to a coordination net,
  as a rising edge on its input would; the answer names the transition it fired (or that
  none was enabled: the event is counted as missed, as the net does with any event).
- `/mcaframe/net/fire` `{"transition": ID, "net": PATH?}`: fire one enabled transition; one
  that is not enabled is refused with the reason (which pre-place is empty, which post-place
  is marked, which guard is false).
- `/mcaframe/group/hold`, `/mcaframe/group/release` `{"group": PATH}`: hold a group's control
  pass off whatever its gate says (as a closed gate does: its modules' safe outputs, then
  nothing), and hand it back to its gate.
- `/mcaframe/task/<command>` `{"module": PATH?, ...arguments}`: a module's own operator
  commands (`operator_commands()`, e.g. cancel or restart the current subtask, a task runner's
  edits), where a plan has them; a command's arguments (`OperatorCommand`) are checked before
  it runs, and an unknown, missing or mistyped one is refused naming it.
- `/mcaframe/run/stop` `{}`: stop the run into its safe state (every safe_state() hook, then
  the stop hooks).

Each acts between two cycles of the container that owns what it changes, and each call and
its answer (or error) goes to `/mcaframe/operator` and into the recording.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from mcaframe.errors import CommandRefused
from mcaframe.live.errors import LiveError
from mcaframe.operator_command import OperatorCommand, as_command

if TYPE_CHECKING:
    from mcaframe.coordination import CoordinationModule
    from mcaframe.live.server import Live
    from mcaframe.plan import Plan

OPERATOR_TOPIC = "/mcaframe/operator"


def _object_schema(properties: dict[str, str], required: tuple[str, ...] = ()) -> dict:
    return {"type": "object", "properties": {k: {"type": "string", "description": v}
                                             for k, v in properties.items()},
            "required": list(required)}


_NET = "path of the coordination module (may be left out when the plan has one)"


class OperatorServices:
    """The services of one live view, each a handler from JSON request to JSON answer."""

    def __init__(self, live: Live):
        self.live = live
        plan = live.plan
        self.nets: dict[str, CoordinationModule] = {m.path: m for m in coordination_modules(plan)}
        self.commands: dict[str, dict[str, Any]] = {}
        offers: dict[str, list[OperatorCommand]] = {}
        for node in plan.nodes:
            for command, offered in node.operator_commands().items():
                self.commands.setdefault(command, {})[node.path] = node
                offers.setdefault(command, []).append(as_command(offered))
        self.handlers: dict[str, tuple[dict, Callable[[int, dict], dict]]] = {
            "/mcaframe/run/stop": (_object_schema({"reason": "why (logged)"}), self.stop),
            "/mcaframe/group/hold": (_object_schema({"group": "group path"}, ("group",)),
                                     lambda client, request: self.hold(client, request, True)),
            "/mcaframe/group/release": (_object_schema({"group": "group path"}, ("group",)),
                                        lambda client, request: self.hold(client, request,
                                                                          False)),
        }
        if self.nets:
            self.handlers["/mcaframe/net/event"] = (
                _object_schema({"event": "event name", "net": _NET}, ("event",)), self.event)
            self.handlers["/mcaframe/net/fire"] = (
                _object_schema({"transition": "transition id or name", "net": _NET},
                               ("transition",)), self.fire)
        for command in self.commands:
            self.handlers[f"/mcaframe/task/{command}"] = (_command_schema(offers[command]),
                                                          self._task_handler(command))

    def _task_handler(self, command: str) -> Callable[[int, dict], dict]:
        return lambda client, request: self.task(client, request, command)

    # ---- SDK plumbing ------------------------------------------------------------------------
    def sdk_services(self) -> list[Any]:
        from foxglove import MessageSchema, Schema, Service, ServiceSchema

        services = []
        for name, (request_schema, _) in self.handlers.items():
            schema = ServiceSchema(
                name=name.strip("/").replace("/", "."),
                request=MessageSchema(encoding="json", schema=Schema(
                    name=f"{name}.request", encoding="jsonschema",
                    data=json.dumps(request_schema).encode())),
                response=MessageSchema(encoding="json", schema=Schema(
                    name=f"{name}.response", encoding="jsonschema",
                    data=json.dumps({"type": "object"}).encode())))
            services.append(Service(name, schema=schema, handler=self._handler(name)))
        return services

    def _handler(self, name: str) -> Callable[[Any], bytes]:
        def handle(request: Any) -> bytes:
            return json.dumps(self.call(name, request.client_id, request.payload)).encode()

        return handle

    def call(self, name: str, client_id: int, payload: bytes) -> dict:
        """Answer one request (raises LiveError, which the client sees as the call's failure);
        the call and its outcome are logged either way."""
        record: dict[str, Any] = {"request": name, "client": client_id}
        try:
            try:
                request = json.loads(payload.decode() or "{}") if payload else {}
            except (UnicodeDecodeError, ValueError) as error:
                raise LiveError(f"{name}: the request is not JSON: {error}") from None
            if not isinstance(request, dict):
                raise LiveError(f"{name}: the request must be a JSON object, got {request!r}")
            record["arguments"] = request
            answer = self.handlers[name][1](client_id, request)
        except Exception as error:
            record["error"] = str(error)
            self.live.log_operator(record)
            if isinstance(error, LiveError | CommandRefused):
                raise LiveError(str(error)) from None
            raise LiveError(f"{name}: {type(error).__name__}: {error}") from error
        record["answer"] = answer
        self.live.log_operator(record)
        return answer

    # ---- services ----------------------------------------------------------------------------
    def _net(self, request: dict) -> CoordinationModule:
        path = request.get("net")
        if path is None:
            if len(self.nets) != 1:
                raise LiveError(f"the plan has {len(self.nets)} coordination nets: name one "
                                f"with \"net\" ({', '.join(self.nets)})")
            return next(iter(self.nets.values()))
        module = self.nets.get(str(path))
        if module is None:
            raise LiveError(f"no coordination net '{path}' (nets: {', '.join(self.nets)})")
        return module

    def _container(self, node: Any) -> str:
        return self.live.plan.container_of[id(node)]

    def event(self, client: int, request: dict) -> dict:
        module = self._net(request)
        event = request.get("event")
        if event not in module.net.events:
            raise LiveError(f"net '{module.path}' has no event {event!r} (events: "
                            f"{', '.join(module.net.events) or 'none'})")

        def post() -> dict:
            fired = module.net_state.post_event(event)
            return {"net": module.path, "event": event, "fired": fired,
                    "missed": fired is None, "marking": _marking(module)}

        return self.live.run_at_boundary(self._container(module), post)

    def fire(self, client: int, request: dict) -> dict:
        module = self._net(request)
        wanted = request.get("transition")
        net = module.net
        transition = next((t for t in net.transitions if wanted in (t.id, t.name)), None)
        if transition is None:
            raise LiveError(f"net '{module.path}' has no transition {wanted!r} (transitions: "
                            f"{', '.join(t.id for t in net.transitions)})")

        def fire() -> dict:
            why = not_enabled_reason(module, transition)
            if why is not None:
                raise LiveError(f"transition '{transition.id}' of net '{module.path}' is not "
                                f"enabled: {why}")
            module.net_state.fire(transition.id, event=None)
            return {"net": module.path, "fired": transition.id, "marking": _marking(module)}

        return self.live.run_at_boundary(self._container(module), fire)

    def hold(self, client: int, request: dict, held: bool) -> dict:
        path = str(request.get("group", ""))
        plan = self.live.plan
        try:
            group = plan.find(path)
        except Exception:  # noqa: BLE001 - named below with what exists
            groups = [n.path for n in plan.nodes if n.is_group and n is not plan.root]
            raise LiveError(f"no group '{path}' (groups: {', '.join(groups) or 'none'})") \
                from None
        if not group.is_group or group is plan.root:
            raise LiveError(f"'{path}' is not a group below the root: only a group's control "
                            "pass can be held")

        def apply() -> dict:
            plan.hold(group.path, held)
            return {"group": group.path, "held": plan.is_held(group.path)}

        return self.live.run_at_boundary(self._container(group), apply)

    def task(self, client: int, request: dict, command: str) -> dict:
        offering = self.commands[command]
        path = request.get("module")
        if path is None:
            if len(offering) != 1:
                raise LiveError(f"several modules offer '{command}': name one with "
                                f"\"module\" ({', '.join(offering)})")
            node = next(iter(offering.values()))
        elif path in offering:
            node = offering[path]
        else:
            raise LiveError(f"no module '{path}' offers '{command}' (offered by: "
                            f"{', '.join(offering)})")

        offered = as_command(node.operator_commands()[command])
        arguments = offered.checked(command, {k: v for k, v in request.items() if k != "module"})

        def run() -> dict:
            result = offered(**arguments)
            return {"module": node.path, "command": command, "result": result}

        if not offered.at_boundary:  # thread-safe by itself (a task edit verifies a net)
            return run()
        return self.live.run_at_boundary(self._container(node), run)

    def stop(self, client: int, request: dict) -> dict:
        reason = f"stopped by the operator (live client {client})"
        if request.get("reason"):
            reason += f": {request['reason']}"
        self.live.stop_run(reason)
        return {"stopping": True, "reason": reason}


def _command_schema(offers: list[OperatorCommand]) -> dict:
    """The request schema of `/mcaframe/task/<command>`: "module", and the arguments of every
    module that offers it (required where all of them require it)."""
    properties: dict[str, dict] = {"module": {"type": "string", "description":
                                              "module path (when several offer it)"}}
    required: set[str] | None = None
    for offer in offers:
        for key, argument in offer.arguments.items():
            properties.setdefault(key, argument.schema())
        mine = {key for key, argument in offer.arguments.items() if argument.required}
        required = mine if required is None else required & mine
    schema: dict = {"type": "object", "properties": properties,
                    "required": sorted(required or ())}
    docs = [offer.doc for offer in offers if offer.doc]
    if docs:
        schema["description"] = docs[0]
    return schema


def _marking(module: CoordinationModule) -> dict[str, int]:
    state = module.net_state
    return {p.id: int(state.tokens(p.id)) for p in module.net.places}


def not_enabled_reason(module: CoordinationModule, transition: Any) -> str | None:
    """Why `transition` may not fire now, in the net's words, or None if it may."""
    state = module.net_state
    empty = [f"'{p}' holds {state.tokens(p)} of {w}" for p, w in transition.inputs
             if state.tokens(p) < w]
    pre = {p for p, _ in transition.inputs}
    marked = [f"'{p}' is marked" for p, _ in transition.outputs
              if p not in pre and state.tokens(p) > 0 and module.net.bitmask]
    reasons = []
    if empty:
        reasons.append("pre-place " + ", ".join(empty))
    if marked:
        reasons.append("post-place " + ", ".join(marked) + " (side condition)")
    if not reasons and not state.is_enabled(transition.id):
        guard = transition.guard
        reasons.append(f"guard '{getattr(guard, 'source', guard)}' is false"
                       if guard is not None else "a place's capacity would be exceeded")
    return "; ".join(reasons) or None


def coordination_modules(plan: Plan) -> list[CoordinationModule]:
    from mcaframe.coordination import CoordinationModule

    return [leaf for leaf in plan.leaves if isinstance(leaf, CoordinationModule)]

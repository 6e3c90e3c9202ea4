"""Who may do what on the bus: one table of roles, the credentials of a home, the router's ACL.

Every process proves its role to the router with Zenoh's user/password authentication; the router's
access control (default deny) is generated from `ROLES` with the key builders of `logos_shared.keys`,
so the rules follow the keys. A role answers the queryables of the services it `serves` (and its own
health), calls only the (service, verb) pairs in `calls`, publishes only its `publishes` topics,
receives only its `subscribes` topics, and declares liveliness tokens only under its own name.

The credentials of every role are generated on first use into ``<home>/bus/users`` (one
``user:password`` a line, mode 600, the home mode 700), so each home has its own; so is the web
dashboard's token, in ``<home>/ui/token``.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterable, Sequence
from pathlib import Path

import msgspec

from logos_shared import keys
from logos_shared.config import Config

ANY_VERB = "*"
"""In `Role.calls`: every verb the service has (from its message module), health included."""

OPERATOR = "operator"
"""The role of `logos` (apollo): the person at the command line."""


class Role(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """What one identity on the bus may do."""

    name: str
    serves: tuple[str, ...] = ()
    """Services whose queryables this role answers (each service's own health is implied)."""
    calls: tuple[tuple[str, str], ...] = ()
    """(service, verb) pairs this role may query; verb ``*`` for all of a service's verbs."""
    publishes: tuple[str, ...] = ()
    subscribes: tuple[str, ...] = ()


_HCG_READS = ("get_node", "get_neighbourhood", "find_causes", "get_requirements", "get_current_state",
              "get_domain_model", "get_entities", "get_plan", "list_plans", "search")

ROLES: tuple[Role, ...] = (
    Role("validator", serves=("validator",)),
    Role("hcg-store", serves=("hcg-store",), calls=(("validator", "validate_change"),),
         publishes=("hcg/changes", "hcg/rejections")),
    Role("talos", serves=("talos",), calls=(("hcg-store", "get_entities"),),
         publishes=("world/states", "world/frames")),
    Role("hermes", serves=("hermes",),
         calls=tuple(("hcg-store", v) for v in ("search", "get_entities", "get_concepts", "get_domain_model")),
         subscribes=("hcg/changes",)),
    Role("sophia", serves=("sophia",),
         calls=(*(("hcg-store", v) for v in (*_HCG_READS, "commit")),
                ("talos", "execute"), ("talos", "simulate"), ("talos", "observe")),
         publishes=("sophia/progress",), subscribes=("hcg/changes", "world/states")),
    Role("dashboard",
         calls=(*(("hcg-store", v) for v in (*_HCG_READS, "get_concepts")),
                *(("sophia", v) for v in ("achieve", "get_goal", "explain_step", "explain_order", "explain_instead",
                                          "explain_replan", "explain_no_plan", "explain_what_if")),
                ("hermes", ANY_VERB), ("talos", "observe")),
         subscribes=("sophia/progress", "hcg/changes", "hcg/rejections", "world/states", "world/frames")),
    Role(OPERATOR,
         calls=(("hcg-store", ANY_VERB), ("sophia", ANY_VERB), ("hermes", ANY_VERB), ("validator", "health"),
                ("dashboard", "health"),
                *(("talos", v) for v in ("observe", "reset", "load_scene", "push", "disturb", "check_domain",
                                         "health"))),
         subscribes=("sophia/progress", "hcg/changes", "hcg/rejections", "world/states", "world/frames")),
)
"""The roles of a LOGOS deployment: the five services, the dashboard and the operator."""


def load_roles(extra: str = "") -> tuple[Role, ...]:
    """`ROLES`, extended by the JSON or TOML file `extra` (``roles = [...]``): a role of a new name is
    added (a service outside LOGOS), one of a known name gains the grants it lists."""
    if not extra:
        return ROLES
    path = Path(extra)
    decode = msgspec.toml.decode if path.suffix == ".toml" else msgspec.json.decode
    merged = {r.name: r for r in ROLES}
    for r in decode(path.read_bytes(), type=dict[str, list[Role]]).get("roles", []):
        old = merged.get(r.name)
        merged[r.name] = r if old is None else Role(
            r.name, *(tuple(dict.fromkeys(getattr(old, f) + getattr(r, f))) for f in
                      ("serves", "calls", "publishes", "subscribes")))
    return tuple(merged.values())


def role(name: str, roles: Sequence[Role] = ROLES) -> Role:
    for r in roles:
        if r.name == name:
            return r
    raise KeyError(f"no bus role named {name!r} (known: {', '.join(r.name for r in roles)})")


# keys ----------------------------------------------------------------------------------------
def _service_keys(service: str) -> list[str]:
    """The query keys of every verb of a LOGOS service (from its message module, health included);
    for a service outside LOGOS, the pattern of all its verbs."""
    from logos_shared.messages import endpoints

    verbs = [ep.verb for ep in endpoints() if ep.service == service]
    if not verbs:
        return [keys.service_pattern(service)]
    return [keys.instances_pattern(service, v) for v in ("health", *verbs)]


def served_keys(r: Role) -> list[str]:
    """Query keys this role answers, at any instance: every verb of its services, and its own health."""
    found = {keys.instances_pattern(r.name, "health")}
    for service in r.serves:
        found.update(_service_keys(service))
    return sorted(found)


def called_keys(r: Role) -> list[str]:
    found = set()
    for service, verb in r.calls:
        found.update(_service_keys(service) if verb == ANY_VERB else [keys.instances_pattern(service, verb)])
    return sorted(found)


def acl_config(roles: Iterable[Role]) -> dict:
    """The router's ``access_control`` section: default deny, one subject and policy per role.

    Flows are seen from the router: a role's own messages arrive on ingress, what it receives leaves
    on egress. So a caller may send queries (ingress) and receive replies (egress) only on keys it
    calls, and a server may declare queryables and reply (ingress), and receive queries (egress),
    only on keys it serves.
    """
    rules, subjects, policies = [], [], []
    every_token = keys.alive_pattern()
    for r in roles:
        ingress = {
            "declare_queryable": served_keys(r),
            "reply": served_keys(r),
            "query": called_keys(r),
            "put": [keys.event_key(t) for t in r.publishes],
            "declare_subscriber": [keys.event_key(t) for t in r.subscribes],
            "liveliness_token": [keys.alive_pattern(r.name)],
            "liveliness_query": [every_token],
            "declare_liveliness_subscriber": [every_token],
        }
        egress = {
            "query": served_keys(r),
            "reply": called_keys(r) + [every_token],
            "put": [keys.event_key(t) for t in r.subscribes],
            # a publisher sends only while it knows of a subscriber, a caller asks only known queryables
            "declare_subscriber": [keys.event_key(t) for t in r.publishes],
            "declare_queryable": called_keys(r),
            "liveliness_token": [every_token],
        }
        names = []
        for flow, grants in (("ingress", ingress), ("egress", egress)):
            for message, key_exprs in grants.items():
                if not key_exprs:
                    continue
                rule_id = f"{r.name}-{flow}-{message}"
                rules.append({"id": rule_id, "messages": [message], "flows": [flow], "permission": "allow",
                              "key_exprs": sorted(set(key_exprs))})
                names.append(rule_id)
        subjects.append({"id": f"subject-{r.name}", "usernames": [r.name]})
        policies.append({"id": f"policy-{r.name}", "rules": names, "subjects": [f"subject-{r.name}"]})
    return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects,
            "policies": policies}


# credentials ---------------------------------------------------------------------------------
def private_folder(path: Path) -> Path:
    """Create `path` (and its parents) if needed and make it owner-only (mode 700)."""
    path.mkdir(parents=True, exist_ok=True, mode=0o700)
    os.chmod(path, 0o700)
    return path


def ensure_credentials(users_file: Path, roles: Iterable[Role]) -> dict[str, str]:
    """The role → password table in `users_file`, generated (mode 600) on first use.

    Concurrent first starts agree: the file appears atomically by a hard link that only one of them
    can make; roles added later (an extra role file) are appended once.
    """
    private_folder(users_file.parent)
    wanted = [r.name for r in roles]
    table = read_credentials(users_file)
    missing = [name for name in wanted if name not in table]
    if not missing:
        return table
    lines = "".join(f"{name}:{secrets.token_urlsafe(24)}\n" for name in missing)
    if not table:
        tmp = users_file.with_name(f".{users_file.name}.{os.getpid()}.tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as out:
            out.write(lines)
        try:
            os.link(tmp, users_file)
        except FileExistsError:
            pass  # another process made it first: use that one
        finally:
            tmp.unlink()
    else:
        fd = os.open(users_file, os.O_WRONLY | os.O_APPEND)
        with os.fdopen(fd, "a") as out:
            out.write(lines)
    return ensure_credentials(users_file, roles)


def read_credentials(users_file: Path) -> dict[str, str]:
    """The role → password table, or empty if the file does not exist yet."""
    try:
        text = users_file.read_text()
    except FileNotFoundError:
        return {}
    table = {}
    for line in text.splitlines():
        name, sep, password = line.partition(":")
        if sep and name not in table:
            table[name] = password
    return table


# the dashboard's token -----------------------------------------------------------------------
def ui_token(home: Path) -> str:
    """The home's dashboard token, generated (mode 600) on first use; concurrent first uses agree."""
    path = private_folder(home / "ui") / "token"
    if not path.exists():
        tmp = path.with_name(f".token.{os.getpid()}.tmp")
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as out:
            out.write(secrets.token_urlsafe(32) + "\n")
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass  # another process made it first: use that one
        finally:
            tmp.unlink()
    return path.read_text().strip()


def dashboard_url(config: Config) -> str:
    """The address that opens the dashboard of this home (it carries the home's UI token)."""
    return f"{config.ui.origin}/?token={ui_token(config.home_path)}"

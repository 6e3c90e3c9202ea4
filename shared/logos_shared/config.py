"""Configuration of every LOGOS process: defaults, then a TOML file, then environment variables.

The file is ``$LOGOS_CONFIG`` or ``<home>/logos.toml``; ``home`` is ``$LOGOS_HOME`` or
``~/.local/share/logos``. Environment variables override single values, so an existing Neo4j server
(``LOGOS_NEO4J_URI``) or Milvus server (``LOGOS_MILVUS_URI``) can replace the embedded defaults.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import msgspec


class ConfigError(ValueError):
    """The configuration file or an environment variable holds an invalid value."""


class BusConfig(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Zenoh: where the router listens, how services reach it, and who this process is on it."""

    router_endpoint: str = "tcp/127.0.0.1:7447"
    mode: str = "client"
    call_timeout_s: float = 5.0
    credentials: str = ""
    """The role → password file (``<home>/bus/users`` unless set); empty in a config built by hand
    means no credentials, and the router then admits nobody."""
    role: str = "operator"
    """The role a process without one of its own (a service sets its name) proves to the router."""
    roles_file: str = ""
    """Extra roles (JSON or TOML, ``roles = [...]``) for services outside LOGOS."""


class Neo4jConfig(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Neo4j: an external server (``uri``) or the embedded launcher (``uri`` empty)."""

    uri: str = ""
    user: str = "neo4j"
    password: str = ""
    database: str = "neo4j"
    host: str = "127.0.0.1"
    port: int = 7687
    heap: str = "512m"
    auth: bool = True


class MilvusConfig(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Milvus: a server URI, or empty for Milvus Lite under the data folder."""

    uri: str = ""
    collection: str = "hcg_nodes"


class ValidatorConfig(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The bounds of one validation: past either, its worker process is killed and the request refused."""

    time_limit_s: float = 20.0
    memory_limit_mb: int = 1024
    workers: int = 2
    """Worker processes: requests beyond this many wait for one to be free."""


class UiConfig(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """The web dashboard: it listens on 127.0.0.1 at this port."""

    port: Annotated[int, msgspec.Meta(ge=1, le=65535)] = 8765

    @property
    def origin(self) -> str:
        return f"http://127.0.0.1:{self.port}"


class Config(msgspec.Struct, frozen=True, forbid_unknown_fields=True):
    """Everything a LOGOS process needs to find its peers and stores."""

    home: str = ""
    bus: BusConfig = BusConfig()
    neo4j: Neo4jConfig = Neo4jConfig()
    milvus: MilvusConfig = MilvusConfig()
    validator: ValidatorConfig = ValidatorConfig()
    ui: UiConfig = UiConfig()

    @property
    def home_path(self) -> Path:
        return Path(self.home)

    @property
    def neo4j_data(self) -> Path:
        return self.home_path / "neo4j"

    @property
    def neo4j_embedded(self) -> bool:
        return not self.neo4j.uri

    @property
    def neo4j_uri(self) -> str:
        return self.neo4j.uri or f"bolt://{self.neo4j.host}:{self.neo4j.port}"

    def neo4j_auth(self) -> tuple[str, str] | None:
        """Credentials for the driver: configured, or the launcher's generated password, or none."""
        if self.neo4j.password:
            return (self.neo4j.user, self.neo4j.password)
        if self.neo4j_embedded and self.neo4j.auth:
            secret = self.neo4j_data / "auth" / "password"
            if secret.exists():
                return (self.neo4j.user, secret.read_text().strip())
            raise ConfigError(f"Neo4j auth is on but {secret} does not exist yet: start Neo4j first")
        return None

    @property
    def milvus_uri(self) -> str:
        return self.milvus.uri or str(self.home_path / "milvus.db")


_ENV: dict[str, tuple[str, str, type]] = {
    "LOGOS_ZENOH_ENDPOINT": ("bus", "router_endpoint", str),
    "LOGOS_CALL_TIMEOUT": ("bus", "call_timeout_s", float),
    "LOGOS_BUS_ROLE": ("bus", "role", str),
    "LOGOS_BUS_ROLES": ("bus", "roles_file", str),
    "LOGOS_NEO4J_URI": ("neo4j", "uri", str),
    "LOGOS_NEO4J_USER": ("neo4j", "user", str),
    "LOGOS_NEO4J_PASSWORD": ("neo4j", "password", str),
    "LOGOS_NEO4J_DATABASE": ("neo4j", "database", str),
    "LOGOS_NEO4J_PORT": ("neo4j", "port", int),
    "LOGOS_NEO4J_HEAP": ("neo4j", "heap", str),
    "LOGOS_NEO4J_AUTH": ("neo4j", "auth", bool),
    "LOGOS_MILVUS_URI": ("milvus", "uri", str),
    "LOGOS_VALIDATOR_TIME_LIMIT": ("validator", "time_limit_s", float),
    "LOGOS_VALIDATOR_MEMORY_LIMIT": ("validator", "memory_limit_mb", int),
    "LOGOS_VALIDATOR_WORKERS": ("validator", "workers", int),
    "LOGOS_UI_PORT": ("ui", "port", int),
}


def _coerce(name: str, raw: str, kind: type):
    if kind is bool:
        lowered = raw.strip().lower()
        if lowered in ("1", "true", "on", "yes"):
            return True
        if lowered in ("0", "false", "off", "no"):
            return False
        raise ConfigError(f"{name}={raw!r}: expected on/off")
    try:
        return kind(raw)
    except ValueError as exc:
        raise ConfigError(f"{name}={raw!r}: expected {kind.__name__}") from exc


def default_home() -> Path:
    """The data folder: ``$LOGOS_HOME`` or ``~/.local/share/logos``."""
    env = os.environ.get("LOGOS_HOME")
    return Path(env) if env else Path.home() / ".local" / "share" / "logos"


def load_config(path: Path | None = None, environ: dict[str, str] | None = None) -> Config:
    """Read the configuration: defaults, the TOML file if present, then environment overrides."""
    environ = dict(os.environ if environ is None else environ)
    home = Path(environ["LOGOS_HOME"]) if environ.get("LOGOS_HOME") else default_home()
    path = path or Path(environ.get("LOGOS_CONFIG") or home / "logos.toml")
    sections: dict[str, dict] = {}
    if path.exists():
        try:
            sections = msgspec.toml.decode(path.read_bytes(), type=dict)
        except msgspec.DecodeError as exc:
            raise ConfigError(f"{path}: {exc}") from exc
    for name, (section, key, kind) in _ENV.items():
        if name in environ:
            sections.setdefault(section, {})[key] = _coerce(name, environ[name], kind)
    sections["home"] = str(Path(sections.get("home") or home).expanduser().resolve())
    bus = sections.setdefault("bus", {})
    if isinstance(bus, dict) and not bus.get("credentials"):
        bus["credentials"] = str(Path(sections["home"]) / "bus" / "users")
    try:
        return msgspec.convert(sections, Config)
    except msgspec.ValidationError as exc:
        raise ConfigError(f"{path}: {exc}") from exc

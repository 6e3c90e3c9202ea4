"""Configuration: defaults, the TOML file, environment overrides, and clear errors."""

from __future__ import annotations

import pytest

from logos_shared.config import ConfigError, load_config


def test_defaults_are_loopback_and_embedded(tmp_path):
    config = load_config(environ={"LOGOS_HOME": str(tmp_path)})
    assert config.bus.router_endpoint == "tcp/127.0.0.1:7447"
    assert config.neo4j_embedded and config.neo4j_uri == "bolt://127.0.0.1:7687"
    assert config.milvus_uri == str(tmp_path / "milvus.db")


def test_file_then_environment(tmp_path):
    (tmp_path / "logos.toml").write_text(
        '[neo4j]\nuri = "bolt://db.internal:7687"\npassword = "from-file"\n[bus]\ncall_timeout_s = 2.5\n'
    )
    config = load_config(environ={"LOGOS_HOME": str(tmp_path), "LOGOS_NEO4J_PASSWORD": "from-env"})
    assert not config.neo4j_embedded
    assert config.neo4j_uri == "bolt://db.internal:7687"
    assert config.neo4j_auth() == ("neo4j", "from-env")
    assert config.bus.call_timeout_s == 2.5


def test_bad_values_are_clear_errors(tmp_path):
    with pytest.raises(ConfigError, match="LOGOS_NEO4J_PORT='abc': expected int"):
        load_config(environ={"LOGOS_HOME": str(tmp_path), "LOGOS_NEO4J_PORT": "abc"})
    (tmp_path / "logos.toml").write_text("[neo4j]\nport = 'x'\n")
    with pytest.raises(ConfigError, match=r"Expected `int`, got `str` - at `\$.neo4j.port`"):
        load_config(environ={"LOGOS_HOME": str(tmp_path)})
    (tmp_path / "logos.toml").write_text("[nope]\n")
    with pytest.raises(ConfigError, match="unknown field `nope`"):
        load_config(environ={"LOGOS_HOME": str(tmp_path)})


def test_embedded_auth_needs_the_generated_password(tmp_path):
    config = load_config(environ={"LOGOS_HOME": str(tmp_path)})
    with pytest.raises(ConfigError, match="start Neo4j first"):
        config.neo4j_auth()
    secret = tmp_path / "neo4j" / "auth"
    secret.mkdir(parents=True)
    (secret / "password").write_text("s3cret\n")
    assert config.neo4j_auth() == ("neo4j", "s3cret")


def test_the_dashboard_port_from_file_then_environment(tmp_path):
    assert load_config(environ={"LOGOS_HOME": str(tmp_path)}).ui.origin == "http://127.0.0.1:8765"
    (tmp_path / "logos.toml").write_text("[ui]\nport = 9000\n")
    assert load_config(environ={"LOGOS_HOME": str(tmp_path)}).ui.port == 9000
    assert load_config(environ={"LOGOS_HOME": str(tmp_path), "LOGOS_UI_PORT": "9001"}).ui.origin == "http://127.0.0.1:9001"
    (tmp_path / "logos.toml").write_text("[ui]\nport = 70000\n")
    with pytest.raises(ConfigError, match=r"\$.ui.port"):
        load_config(environ={"LOGOS_HOME": str(tmp_path)})

"""The web dashboard on the real stack started by `logos up`: who gets in, and, in headless Chromium
(Debian's, driven through its chromedriver), a request typed in the box reaching "goal achieved"
with the plan graph, the moving world, the HCG explorer and validation failures on the page.

Screenshots go to the test's tmp folder and to ``test-artifacts/dashboard/``."""

from __future__ import annotations

import http.client
import json
import re
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import pytest

from logos_shared.bus import Bus
from logos_shared.config import load_config
from logos_shared.graph import GraphChange, NodeRecord
from logos_shared.messages import hcg_store as hcg
from logos_shared.messages import talos

from conftest import free_port, user_env
from support.sockets import LOOPBACK, listening_addresses
from support.waiting import wait_until

ARTIFACTS = Path(__file__).resolve().parents[1] / "test-artifacts" / "dashboard"
CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
GOAL_S = 400.0
"""A goal on a loaded 2-core machine: parse, plan, rehearse, four steps through the physics."""


def logos(env, *args, timeout=400) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "logos_apollo.cli", *args], env=env, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def user(tmp_path_factory):
    """A user's stack, up with the pick-and-place domain and its scene; stopped at the end."""
    port = free_port()
    env = user_env(tmp_path_factory.mktemp("dashboard-home"), LOGOS_UI_PORT=str(port), LOGOS_CALL_TIMEOUT="30")
    up = logos(env, "up")
    try:
        assert up.returncode == 0, up.stdout + up.stderr
        loaded = logos(env, "ontology", "load")
        assert loaded.returncode == 0, loaded.stdout + loaded.stderr
        yield env | {"up_stdout": up.stdout, "port": str(port)}
    finally:
        logos(env, "down")


@pytest.fixture()
def operator(user, monkeypatch) -> Bus:
    for key, value in user.items():
        if key.startswith("LOGOS_"):
            monkeypatch.setenv(key, value)
    with Bus(load_config().bus) as bus:
        yield bus


def token_of(user) -> str:
    return (Path(user["LOGOS_HOME"]) / "ui" / "token").read_text().strip()


def get(user, path: str, method: str = "GET", body: bytes | None = None, **headers: str) -> http.client.HTTPResponse:
    port = int(user["port"])
    headers.setdefault("Host", f"127.0.0.1:{port}")
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    conn.request(method, path, body=body if body is not None else b"{}" if method == "POST" else None, headers=headers)
    response = conn.getresponse()
    response.body = response.read()
    conn.close()
    return response


def test_up_and_status_print_the_address_with_the_homes_token(user):
    token = token_of(user)
    address = f"http://127.0.0.1:{user['port']}/?token={token}"
    assert f"dashboard: {address}" in user["up_stdout"]
    status = logos(user, "status")
    assert status.returncode == 0, status.stdout + status.stderr
    assert address in status.stdout
    assert (Path(user["LOGOS_HOME"]) / "ui" / "token").stat().st_mode & 0o777 == 0o600
    assert listening_addresses(int(user["port"])) <= LOOPBACK


def test_only_the_token_gets_in(user):
    token = token_of(user)
    cookie = f"logos_ui_{user['port']}={token}"
    for path in ("/", "/events", "/api/state", "/static/app.js", "/vendor/cytoscape.mjs", "/nosuch"):
        refused = get(user, path)
        assert refused.status == 401, path
        assert refused.body.startswith(b"401: ") and b"logos up" in refused.body, refused.body
    assert get(user, "/?token=not-the-token").status == 401
    assert get(user, "/", Cookie=f"logos_ui_{user['port']}=not-the-token").status == 401
    assert get(user, "/", Cookie=f"logos_ui_1={token}").status == 401  # another dashboard's cookie name

    entry = get(user, f"/?token={token}")
    assert entry.status == 303 and entry.getheader("Location") == "/"
    assert entry.getheader("Set-Cookie") == f"{cookie}; Path=/; HttpOnly; SameSite=Strict"
    page = get(user, "/", Cookie=cookie)
    assert page.status == 200 and b"LOGOS dashboard" in page.body
    assert get(user, "/vendor/cytoscape.mjs", Cookie=cookie).status == 200
    assert get(user, "/vendor/../package.json", Cookie=cookie).status == 404

    # the token is not enough from another name or another page (DNS rebinding, cross-site requests)
    assert get(user, "/", Cookie=cookie, Host=f"evil.example:{user['port']}").status == 403
    assert get(user, f"/?token={token}", Host="evil.example").status == 403
    assert get(user, "/api", "POST", Cookie=cookie, Origin="http://evil.example").status == 403
    assert get(user, "/api", "POST", Cookie=cookie).status == 403  # a change without the page's Origin
    assert get(user, "/api", "POST", Origin=f"http://127.0.0.1:{user['port']}").status == 401
    origin = f"http://127.0.0.1:{user['port']}"
    bad = get(user, "/api", "POST", Cookie=cookie, Origin=origin)
    assert bad.status == 400 and b"type" in bad.body  # a page request of no known kind, named
    huge = get(user, "/api", "POST", Cookie=cookie, Origin=origin, **{"Content-Length": "99999999"})
    assert huge.status == 400 and b"Content-Length" in huge.body
    question = get(user, "/api", "POST", Cookie=cookie, Origin=origin, body=b'{"type": "why", "plan_id": "nosuch", "step": 0}')
    assert question.status in (400, 404), question.body  # the services' typed error, passed on
    assert json.loads(question.body)["type"] == "error"


@pytest.fixture()
def browser(user, request, tmp_path):
    """Headless Chromium on the dashboard, logged in through the printed address; screenshots at the end."""
    if CHROMIUM is None or CHROMEDRIVER is None:
        pytest.skip("chromium and chromedriver are not installed (scripts/setup installs them with apt-get)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--window-size=1600,1150",
                 "--enable-unsafe-swiftshader", f"--user-data-dir={tmp_path / 'chromium'}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER, log_output=str(tmp_path / "chromedriver.log")),
                              options=options)
    driver.set_script_timeout(30)
    shots: list[Path] = []

    def shot(name: str) -> None:
        path = tmp_path / f"{request.node.name}-{name}.png"
        driver.save_screenshot(str(path))
        shots.append(path)

    driver.get(f"http://127.0.0.1:{user['port']}/?token={token_of(user)}")
    driver.shot = shot
    try:
        yield driver
    finally:
        shot("end")
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        for path in shots:
            shutil.copy(path, ARTIFACTS / path.name)
        driver.quit()


def text_of(driver, css: str) -> str:
    return driver.execute_script(f"return document.querySelector({css!r})?.textContent ?? ''")


def goal_outcome(driver) -> str:
    """The end of the goal the page's request started, as the page shows it."""
    goal_id = wait_until(lambda: driver.execute_script(
        "return document.querySelector('#request-reply [data-goal]')?.dataset.goal"), 120, "sophia accepting the goal")
    return wait_until(lambda: driver.execute_script("return document.querySelector('#stages').dataset.goal") == goal_id
                      and (t := text_of(driver, "#goal-status")) in ("goal achieved", "goal failed") and t,
                      GOAL_S, "the goal's end on the page")


def test_a_request_typed_in_the_box_reaches_goal_achieved(user, operator, browser):
    from selenium.webdriver.common.by import By

    operator.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
    wait_until(lambda: text_of(browser, "#connection") == "live", 60, "the page's live stream open")
    assert "/?token=" not in browser.current_url  # the token left the address bar for a cookie
    wait_until(lambda: browser.execute_script("return Object.keys(window.logos.bodies).length") >= 5, 60,
               "the world drawn (table, bin, three blocks, gripper)")
    browser.shot("loaded")

    box = browser.find_element(By.ID, "request")
    box.send_keys("put the red block in the bin")
    browser.find_element(By.CSS_SELECTOR, "#request-form button").click()
    status = goal_outcome(browser)
    assert "in(red_block, target_bin)" in text_of(browser, "#request-reply")  # hermes's goal, under the box
    browser.shot("achieved")
    assert status == "goal achieved", text_of(browser, "#stages")
    stages = browser.execute_script(
        "return [...document.querySelectorAll('#stages li')].map(li => li.dataset.stage)")
    for stage in ("received", "planned", "validated", "rehearsed", "executing", "executed", "achieved"):
        assert stage in stages

    steps = wait_until(lambda: browser.execute_script(
        "return window.logos.planGraph.nodes('.step').map(n => n.data('label'))"), 60, "the plan graph drawn")
    assert [re.sub(r"\(.*", "", s) for s in steps] == ["0: MoveToPreGrasp", "1: Grasp", "2: MoveToPlace", "3: Release"]
    links = browser.execute_script("return window.logos.planGraph.edges('.causal').map(e => e.data('label'))")
    assert "holding(gripper, red_block)" in links
    done = browser.execute_script("return window.logos.planGraph.nodes('.step.done').length")
    assert done == 4, "every executed step is marked done on the graph"
    assert browser.execute_script("return window.logos.framesSeen()") > 20, "the world moved frame by frame"
    red = browser.execute_script("return window.logos.bodies.red_block.position.toArray()")
    bin_at = browser.execute_script("return window.logos.bodies.target_bin.position.toArray()")
    assert abs(red[0] - bin_at[0]) < 0.06 and abs(red[1] - bin_at[1]) < 0.06, (red, bin_at)

    # a step of the graph opens its "why"
    browser.execute_script("window.logos.planGraph.nodes('#s1').emit('tap')")
    why = wait_until(lambda: text_of(browser, "#why-answer"), 60, "the why of step 1")
    assert "holding" in why or "hold" in why, why
    browser.shot("why")


def test_a_clarifying_question_is_answered_with_hermes_choices(user, operator, browser):
    from selenium.webdriver.common.by import By

    operator.call(talos.LOAD_SCENE, talos.LoadScene(from_hcg=True), timeout=60)
    wait_until(lambda: text_of(browser, "#connection") == "live", 60, "the page's live stream open")
    browser.find_element(By.ID, "request").send_keys("put the block in the bin")
    browser.find_element(By.CSS_SELECTOR, "#request-form button").click()
    candidates = wait_until(lambda: browser.execute_script(
        "return [...document.querySelectorAll('#request-reply button.choice')].map(b => b.dataset.candidate)"),
        120, "the clarifying question's choices")
    assert {"red_block", "blue_block", "green_block"} <= set(candidates)
    browser.shot("question")
    browser.find_element(By.CSS_SELECTOR, "#request-reply button[data-candidate='blue_block']").click()
    status = goal_outcome(browser)
    assert "in(blue_block, target_bin)" in text_of(browser, "#request-reply")  # the goal of the chosen block
    assert status == "goal achieved", text_of(browser, "#stages")


def test_the_hcg_explorer_and_validation_failures_as_they_happen(user, operator, browser):
    from selenium.webdriver.common.by import By

    wait_until(lambda: text_of(browser, "#connection") == "live", 60, "the page's live stream open")
    browser.find_element(By.ID, "search").send_keys("the red cube")
    browser.find_element(By.CSS_SELECTOR, "#search-form button").click()
    wait_until(lambda: browser.find_elements(By.CSS_SELECTOR, "#hits a[data-uuid]"), 60, "search hits")
    names = [a.text for a in browser.find_elements(By.CSS_SELECTOR, "#hits a")]
    assert "red_block" in names[:3], names
    next(a for a in browser.find_elements(By.CSS_SELECTOR, "#hits a") if a.text == "red_block").click()
    wait_until(lambda: "holds now" in text_of(browser, "#node-detail"), 60, "the red block's states")
    assert "on(red_block, table)" in text_of(browser, "#node-detail") or "in(red_block" in text_of(browser, "#node-detail")
    around = browser.execute_script("return window.logos.nodeGraph.nodes().length")
    assert around > 3, "the block's neighbourhood: its type, its states, ..."

    refused = operator.call(hcg.COMMIT, hcg.Commit(change=GraphChange(upsert_nodes=(
        NodeRecord(str(uuid.uuid4()), ("Entity",), {"name": "ghost", "position_x": "not a number"}),)),
        reason="a bad change on purpose"))
    assert isinstance(refused, hcg.Rejected)
    wait_until(lambda: "a bad change on purpose" in text_of(browser, "#rejections"), 60,
               "the refused change on the page")
    assert refused.violations[0].message in text_of(browser, "#rejections")
    browser.shot("explorer")

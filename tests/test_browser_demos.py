"""The lecture demos and notebook 01 in a real browser: JupyterLab in headless Chromium, as a
lecturer meets it at a 1024 x 768 projector.

A lecturer opens a demo in JupyterLab and runs it; what nbclient checks (the kernel side) says
nothing about what the room then sees. This test starts JupyterLab on 127.0.0.1 (a free port, a
random token, its own settings and runtime folders, the course's JupyterLab defaults as
``qlearn-edu course`` installs them) over a copy of the committed notebooks, opens every demo of
``notebooks/demos/`` (found there: a new demo is tested without being listed) and notebook 01 in
Chromium at 1024 x 768 in JupyterLab's default layout (the file browser open), runs all cells
from the Run menu, and checks in the page:

* every widget rendered: no "Error displaying widget", no "Loading widget" left; the browser
  console has no error; no notification pop-up (JupyterLab's "get notified about official
  Jupyter news?" would cover the status line) — and JupyterLab serves the course's default
  ``fetchNews: "false"``;
* in the default layout: no control label cut off, nothing scrolls sideways, every button has a
  tooltip, the title's formula is on one line, no enabled slider sits at an end stop;
* after the one documented lecture-view action (the demo's *lecture view* button: the demo alone,
  full screen): the smallest figure text (the figure's smallest font, scaled by the image's shown
  over natural width) is at least 14 px, the demo fits the screen without scrolling, every
  slider's track is at least ``MIN_TRACK_PX`` long (a 40 px drag moves it by at most 16 % of its
  range), no label is cut off;
* every control of the demo, moved as a lecturer would (a slider dragged 40 px, a toggle or
  checkbox clicked, a menu choice, a number typed, play pressed, each button clicked), visibly
  acts: the picture or the status line changes, and the kernel's callback got there within
  ``FEEDBACK_CPU_S`` CPU seconds (measured in the kernel, see ``DemoWidget.feedback``; the wall
  time from the move to the change in the page is recorded too, but a busy shared machine
  stretches it, so it is not asserted);
* Esc-free exit: the button again leaves full screen.

That no legend covers data and no texts touch is checked on the figures themselves
(tests/test_widgets_lecture.py), for more settings than a browser run can afford.

Screenshots go to ``test-artifacts/browser/`` (ignored by git; CI keeps them as artefacts), and
``test-artifacts/browser/measurements.json`` records the measurements. The test needs Chromium
and its driver (``/usr/bin/chromium``, ``/usr/bin/chromedriver``: Debian's ``chromium`` and
``chromium-driver``, which ``.ci/run`` installs) and the ``selenium`` package (the dev extra);
it skips without them, except in CI (``CI=true``), where it fails.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
from committed import ROOT, SKIP_REASON, committed_tree

from qlearn_edu._lab_settings import ensure_lab_settings

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
ARTIFACTS = ROOT / "test-artifacts" / "browser"
WIDTH, HEIGHT = 1024, 768
MIN_TEXT_PX = 14.0
MIN_TRACK_PX = 250.0
DRAG_PX = 40
FEEDBACK_CPU_S = 1.0
NOTEBOOKS = ["01_mdps_and_value_iteration.ipynb"]


def _missing() -> str | None:
    if not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()):
        return f"Chromium or chromedriver not installed ({CHROMIUM}, {CHROMEDRIVER}; Debian: chromium chromium-driver)"
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "the selenium package is not installed (pip install -e '.[dev]')"
    if shutil.which("jupyter-lab", path=str(Path(sys.executable).parent)) is None:
        return "JupyterLab is not installed in this environment (pip install -e '.[notebooks]')"
    return None


_why = _missing()
if _why is not None:
    if os.environ.get("CI", "").lower() == "true":
        raise RuntimeError(f"CI=true but the browser test cannot run: {_why}")
    pytest.skip(_why, allow_module_level=True)

from selenium import webdriver  # noqa: E402
from selenium.common.exceptions import ElementClickInterceptedException, TimeoutException  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402
from selenium.webdriver.support.ui import Select, WebDriverWait  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """JupyterLab serving a copy of the committed notebooks; yields (base URL, token, root)."""
    notebooks = committed_tree("notebooks")
    if notebooks is None:
        pytest.skip(SKIP_REASON)
    home = tmp_path_factory.mktemp("lab")
    root = home / "course"
    shutil.copytree(notebooks, root, ignore=shutil.ignore_patterns("*.py"))
    ensure_lab_settings()  # what `qlearn-edu course` does (a wheel install has it already)
    port, token = _free_port(), secrets.token_hex(16)
    bindir = str(Path(sys.executable).parent)
    env = {
        **os.environ,
        "PATH": bindir + os.pathsep + os.environ.get("PATH", ""),  # kernels run this interpreter
        "JUPYTER_CONFIG_DIR": str(home / "config"),
        "JUPYTER_RUNTIME_DIR": str(home / "runtime"),
        "JUPYTERLAB_SETTINGS_DIR": str(home / "settings"),  # a new user: no settings of their own
        "JUPYTERLAB_WORKSPACES_DIR": str(home / "workspaces"),
        "MPLBACKEND": "Agg",
    }
    env.pop("JUPYTERLAB_DIR", None)
    log = (home / "lab.log").open("w")
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "jupyter",
            "lab",
            "--no-browser",
            "--ServerApp.ip=127.0.0.1",
            f"--ServerApp.port={port}",
            "--ServerApp.port_retries=0",
            f"--IdentityProvider.token={token}",
            f"--ServerApp.root_dir={root}",
            "--LabApp.news_url=",
            "--LabApp.extension_manager=readonly",  # no look-ups of extensions on a package index
            *(["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []),
        ],
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        cwd=root,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        for _ in range(240):
            if proc.poll() is not None:
                break
            try:
                urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2)
                break
            except OSError:
                time.sleep(0.5)
        else:
            pytest.fail("JupyterLab did not start within 120 s")
        if proc.poll() is not None:
            pytest.fail("JupyterLab exited:\n" + (home / "lab.log").read_text()[-3000:])
        yield base, token, root
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--disable-dev-shm-usage",
        f"--window-size={WIDTH},{HEIGHT}",
        f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}",
    ):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    driver.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False},
    )
    try:
        yield driver
    finally:
        driver.quit()


# -- driving JupyterLab ---------------------------------------------------------------------------
def _wait(driver, seconds: float, condition, message: str):
    try:
        return WebDriverWait(driver, seconds, poll_frequency=0.1).until(lambda d: condition(d))
    except TimeoutException:
        _shot(driver, "timeout-" + message.split()[0])
        pytest.fail(f"{message} (waited {seconds:g} s)")


def _shot(driver, name: str) -> Path:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    path = ARTIFACTS / f"{name.replace('/', '_').replace('.ipynb', '')}.png"
    driver.save_screenshot(str(path))
    return path


# JupyterLab's own race, seen in CI under load with a late "Select Kernel" dialog: its debugger
# asks the kernel for its state while the session changes, and logs the cancelled request. It
# says nothing about the page (no debugger is used here); any other console error still fails.
_LAB_RACES = ("Could not restore the debugger state:",)


def _console_errors(driver) -> list[str]:
    return [
        e["message"]
        for e in driver.get_log("browser")
        if e["level"] == "SEVERE" and not any(r in e["message"] for r in _LAB_RACES)
    ]


def _kernel_idle(driver) -> bool:
    return driver.execute_script(
        "const s = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook-ExecutionIndicator')"
        " || document.querySelector('.jp-Notebook-ExecutionIndicator');"
        "return !!s && s.getAttribute('data-status') === 'idle';"
    )


def _open(driver, base: str, token: str, name: str) -> None:
    driver.get(f"{base}/lab/tree/{name}?token={token}&reset")
    _wait(
        driver,
        90,
        lambda d: d.find_elements(By.CSS_SELECTOR, ".jp-Notebook .jp-Cell"),
        f"{name} did not open",
    )

    def kernel_idle(d) -> bool:
        # On a busy machine JupyterLab may ask which kernel to start: accept its preselection.
        d.execute_script("const b = document.querySelector('.jp-Dialog .jp-mod-accept'); if (b) b.click();")
        return _kernel_idle(d) and not d.find_elements(By.CSS_SELECTOR, ".jp-Dialog")

    _wait(driver, 300, kernel_idle, f"the kernel of {name} did not start")
    # JupyterLab's default layout, as a lecturer first meets it: the file browser open.
    assert driver.find_elements(By.CSS_SELECTOR, "#jp-left-stack:not(.lm-mod-hidden)"), (
        f"{name}: the file browser is not open (not JupyterLab's default layout)"
    )


def _run_all(driver, name: str, seconds: float) -> None:
    run_all = "//div[contains(@class,'lm-Menu-itemLabel') and text()='Run All Cells']"

    def started(d) -> bool:  # some cell is queued or has run: the click reached the notebook
        prompts = d.execute_script(
            "return [...document.querySelectorAll('.jp-CodeCell .jp-InputPrompt')].map(p => p.textContent);"
        )
        return any(p.strip() not in ("", "[ ]:") for p in prompts)

    # A click on the menu can be lost while JupyterLab is still settling (seen under load: the
    # cells stayed at [ ]), or land on a dialog JupyterLab opened late (seen once in CI, after
    # the kernel was idle: the kernel's preselection asked again); accept the dialog, say which
    # it was, and try again, a few times, before waiting for the cells.
    for attempt in range(3):
        titles = driver.execute_script(
            "const ds = [...document.querySelectorAll('.jp-Dialog')];"
            "const t = ds.map(d => (d.querySelector('.jp-Dialog-header') || d).textContent.trim());"
            "ds.forEach(d => { const b = d.querySelector('.jp-mod-accept'); if (b) b.click(); });"
            "return t;"
        )
        if titles:
            print(f"{name}: accepted JupyterLab's dialog(s) {titles} before Run All Cells")

            def settled(d) -> bool:  # accept again while it is open (it may open twice), then idle
                d.execute_script(
                    "const b = document.querySelector('.jp-Dialog .jp-mod-accept'); if (b) b.click();"
                )
                return not d.find_elements(By.CSS_SELECTOR, ".jp-Dialog") and _kernel_idle(d)

            try:
                WebDriverWait(driver, 120, poll_frequency=0.1).until(settled)
            except TimeoutException:  # seen twice in CI under load: the page, reloaded, recovers
                print(f"{name}: the dialog stayed or the kernel never idled after it; reloading the page")
                driver.refresh()

                def reopened(d) -> bool:
                    d.execute_script(
                        "const b = document.querySelector('.jp-Dialog .jp-mod-accept'); if (b) b.click();"
                    )
                    return bool(d.find_elements(By.CSS_SELECTOR, ".jp-Notebook .jp-Cell")) and settled(d)

                _wait(
                    driver,
                    300,
                    reopened,
                    f"{name}: JupyterLab's dialog {titles} stayed open or the kernel never idled, even after a reload",
                )
                # What the broken session logged (the reloaded page's socket to the kernel it had
                # replaced: 404) is not the page's: its errors from here on are checked.
                driver.get_log("browser")
        try:
            driver.find_element(
                By.XPATH, "//div[contains(@class,'lm-MenuBar-itemLabel') and text()='Run']"
            ).click()
            _wait(driver, 10, lambda d: d.find_elements(By.XPATH, run_all), "the Run menu did not open")
            driver.find_element(By.XPATH, run_all).click()
        except ElementClickInterceptedException:  # a dialog opened meanwhile: the next try accepts it
            if attempt == 2:
                _shot(driver, "dialog-run-all-" + name)
                raise
            continue
        try:
            WebDriverWait(driver, 30, poll_frequency=0.25).until(started)
            break
        except TimeoutException:
            if attempt == 2:
                _shot(driver, "timeout-run-all-" + name)
                pytest.fail(f"{name}: Run All Cells did not start any cell (3 tries)")

    def done(d) -> bool:
        prompts = d.execute_script(
            "return [...document.querySelectorAll('.jp-CodeCell .jp-InputPrompt')].map(p => p.textContent);"
        )
        return (
            _kernel_idle(d)
            and prompts
            and all(p.strip().startswith("[") and p.strip()[1:-2].isdigit() for p in prompts)
        )

    _wait(driver, seconds, done, f"{name}: not every cell ran")


def _page_text(driver) -> str:
    return driver.execute_script(
        "return document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden)').innerText;"
    )


def _toasts(driver) -> list[str]:
    return driver.execute_script(
        "return [...document.querySelectorAll('.Toastify__toast, .jp-toast-message')]"
        ".filter(e => e.offsetParent !== null).map(e => e.innerText.trim());"
    )


def _check_rendered(driver, name: str) -> None:
    text = _page_text(driver)
    assert "Error displaying widget" not in text, f"{name}: a widget failed to render"
    assert "Loading widget" not in text, f"{name}: a widget never rendered"
    assert "Traceback" not in text and "Error in " not in text, f"{name}: an error is shown:\n{text[-2000:]}"
    assert not _toasts(driver), f"{name}: a notification covers the page: {_toasts(driver)}"


# -- measuring a demo ---------------------------------------------------------------------------
_MEASURE = """
const demo = document.querySelector('.qlearn-demo');
const img = demo.querySelector('img.widget-image');
const meta = demo.querySelector('.qlearn-figure-meta');
const shown = e => e.offsetParent !== null || e === document.fullscreenElement;
const panel = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-WindowedPanel-outer')
           || document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden) .jp-Notebook');
const cut = [...demo.querySelectorAll('.widget-label, .widget-toggle-button, button, label')]
  .filter(e => shown(e) && e.scrollWidth > e.clientWidth + 1).map(e => e.innerText.trim());
const untitled = [...demo.querySelectorAll('.widget-toggle-button, button')]
  .filter(e => shown(e) && !e.closest('.widget-play') && !(e.title || '').trim()).map(e => e.innerText.trim());
const sliders = [...demo.querySelectorAll('.widget-slider')].filter(shown).map(s => {
  const track = s.querySelector('.noUi-target') || s.querySelector('.slider-container');
  const handle = s.querySelector('.noUi-handle');
  const label = s.querySelector('.widget-label');
  return {label: label ? label.innerText.trim() : '', track: track ? track.getBoundingClientRect().width : -1,
          disabled: !!(track && track.hasAttribute('disabled')) || s.classList.contains('mod-disabled'),
          now: handle ? parseFloat(handle.getAttribute('aria-valuenow')) : NaN,
          min: handle ? parseFloat(handle.getAttribute('aria-valuemin')) : NaN,
          max: handle ? parseFloat(handle.getAttribute('aria-valuemax')) : NaN};
});
const formula = demo.querySelector('.qlearn-title .qlearn-nowrap');
const box = demo.getBoundingClientRect();
return {
  min_text_image_px: meta ? parseFloat(meta.dataset.minTextPx) : NaN,
  natural_width: img.naturalWidth, shown_width: img.clientWidth, shown_height: img.clientHeight,
  demo_width: box.width, demo_height: box.height,
  demo_scroll_height: demo.scrollHeight, demo_client_height: demo.clientHeight,
  view_height: panel ? panel.clientHeight : NaN, view_width: panel ? panel.clientWidth : NaN,
  fullscreen: document.fullscreenElement === demo,
  cut_labels: cut, buttons_without_tooltip: untitled, sliders: sliders,
  formula_height: formula ? formula.getBoundingClientRect().height : null,
  formula_font_px: formula ? parseFloat(getComputedStyle(formula).fontSize) : null,
  overflow_x: [...demo.querySelectorAll('*')]
    .filter(e => shown(e) && e.scrollWidth > e.clientWidth + 1 && ['auto', 'scroll'].includes(getComputedStyle(e).overflowX))
    .map(e => `${e.tagName}.${[...e.classList].join('.')} ${e.scrollWidth}>${e.clientWidth}`),
  inner: [window.innerWidth, window.innerHeight, window.devicePixelRatio],
};
"""


def _measure(driver) -> dict:
    m = driver.execute_script(_MEASURE)
    m["min_text_screen_px"] = m["min_text_image_px"] * m["shown_width"] / m["natural_width"]
    return m


def _state(driver) -> dict:
    """What a move may change: the picture (its blob URL changes with the PNG), the status
    line (its text, or its flash when a note repeats itself), and the kernel's record of
    callbacks (runs and feedback times, from the demo's meta)."""
    return driver.execute_script(
        """
        const demo = document.querySelector('.qlearn-demo');
        const meta = demo.querySelector('.qlearn-figure-meta');
        const status = demo.querySelector('.qlearn-status');
        return {src: demo.querySelector('img.widget-image').src,
                status: status.innerText + ' | ' + status.className,  // a note flashes it
                moves: meta ? parseInt(meta.dataset.moves) : 0,
                feedback: meta ? JSON.parse(meta.dataset.feedback || '{}') : {}};
        """
    )


#: Where the page puts each kind of control (ipywidgets' classes), in the order they are tried.
_KINDS = [
    ("widget-play", ".widget-play"),
    ("slider", ".widget-slider"),
    ("toggle", ".widget-toggle-buttons"),
    ("checkbox", ".widget-checkbox"),
    ("dropdown", ".widget-dropdown"),
    ("number", ".widget-text"),
    ("button", "button.jupyter-button"),
]
_FIND = """
const [selector, kinds] = arguments;
const demo = document.querySelector('.qlearn-demo');
const visible = e => e.offsetParent !== null;
const counts = {};
const out = [];
for (const e of demo.querySelectorAll(selector)) {
  if (!visible(e) || e.closest('.qlearn-lecture-button')) continue;
  if (e.tagName === 'BUTTON' && (e.closest('.widget-toggle-buttons') || e.closest('.widget-play'))) continue;
  const kind = kinds.find(([k, sel]) => e.matches(sel))[0];
  counts[kind] = (counts[kind] || 0) + 1;
  const texts = [...e.querySelectorAll('.widget-label, label'), e].map(x => x.innerText.replace(/\u200b/g, '').trim());
  out.push([kind, counts[kind] - 1, texts.find(t => t) || kind]);
}
return out;
"""


def _controls(driver) -> list[tuple[str, int, str]]:
    """The demo's controls as the page shows them (the lecture-view button excepted), in page
    order: (kind, index among the demo's controls of that kind, label)."""
    selector = ", ".join(sel for _, sel in _KINDS)
    return [tuple(c) for c in driver.execute_script(_FIND, selector, [list(k) for k in _KINDS])]


def _element(driver, kind: str, index: int):
    selector = dict(_KINDS)[kind]
    demo = driver.find_element(By.CSS_SELECTOR, ".qlearn-demo")
    found = [
        e
        for e in demo.find_elements(By.CSS_SELECTOR, selector)
        if e.is_displayed()
        and "qlearn-lecture-button" not in (e.get_attribute("class") or "")
        and not (
            kind == "button"
            and driver.execute_script(
                "return !!(arguments[0].closest('.widget-toggle-buttons') || arguments[0].closest('.widget-play'));",
                e,
            )
        )
    ]
    return found[index]


def _move(driver, kind: str, index: int) -> str | None:
    """Move one control as a lecturer would; returns what was done (None: it is disabled)."""
    e = _element(driver, kind, index)
    if kind == "button":
        e.click()
        return "clicked"
    if kind == "checkbox":
        e.find_element(By.TAG_NAME, "input").click()
        return "clicked"
    if kind == "toggle":
        other = [
            b for b in e.find_elements(By.TAG_NAME, "button") if "mod-active" not in b.get_attribute("class")
        ]
        assert other, "a toggle without another option"
        other[0].click()
        return f"chose {other[0].text.strip()!r}"
    if kind == "dropdown":
        select = Select(e.find_element(By.TAG_NAME, "select"))
        now = select.first_selected_option.text
        choice = next(o.text for o in select.options if o.text != now)
        select.select_by_visible_text(choice)
        return f"chose {choice!r}"
    if kind == "number":
        box = e.find_element(By.TAG_NAME, "input")
        value = int(float(box.get_attribute("value"))) + 1
        box.send_keys(Keys.CONTROL, "a")
        box.send_keys(str(value), Keys.ENTER)
        return f"typed {value}"
    if kind == "slider":
        track = e.find_element(By.CSS_SELECTOR, ".noUi-target")
        if track.get_attribute("disabled") is not None:
            return None
        handle = e.find_element(By.CSS_SELECTOR, ".noUi-handle")
        room_right = track.rect["x"] + track.rect["width"] - (handle.rect["x"] + handle.rect["width"] / 2)
        dx = DRAG_PX if room_right > DRAG_PX + 2 else -DRAG_PX
        ActionChains(driver).click_and_hold(handle).move_by_offset(dx // 2, 0).move_by_offset(
            dx - dx // 2, 0
        ).release().perform()
        return f"dragged {dx:+d} px"
    if kind == "widget-play":
        e.find_elements(By.TAG_NAME, "button")[0].click()  # play (then pause, stop, repeat)
        return "pressed play"
    raise AssertionError(f"cannot move a {kind}")


def _moved(before: dict, after: dict) -> list[str]:
    """The callbacks that ran between two states of the demo."""
    return [k for k, (runs, _) in after["feedback"].items() if runs > before["feedback"].get(k, [0])[0]]


def _check_control(driver, name: str, kind: str, index: int, label: str, record: list) -> None:
    before = _state(driver)
    did = _move(driver, kind, index)
    if did is None:
        record.append({"control": label, "kind": kind, "did": "disabled: not moved"})
        return
    t0 = time.perf_counter()

    def changed(d) -> bool:
        now = _state(d)
        return now["src"] != before["src"] or now["status"] != before["status"]

    what = f"{name}: moving {label!r} ({did})"
    _wait(driver, 120, changed, f"{what} changed neither the picture nor the status line")
    wall = time.perf_counter() - t0
    if kind == "widget-play":
        time.sleep(1.5)  # a step or two
        _element(driver, kind, index).find_elements(By.TAG_NAME, "button")[1].click()  # pause
    _wait(driver, 900, _kernel_idle, f"{what}: the kernel stayed busy")
    time.sleep(0.3)  # the last state messages
    after = _state(driver)
    ran = _moved(before, after)
    cpu = {k: after["feedback"][k][1] for k in ran}
    record.append(
        {"control": label, "kind": kind, "did": did, "wall_s_to_first_change": round(wall, 2), "cpu_s": cpu}
    )
    assert ran, f"{what} ran no callback in the kernel"
    for k, seconds in cpu.items():
        assert seconds is not None, f"{what}: its callback {k!r} changed nothing visible"
        assert seconds <= FEEDBACK_CPU_S, (
            f"{what}: {k!r} took {seconds:.2f} CPU s to change the picture or status"
        )


TIMES: dict[str, float] = {}
MEASURED: dict[str, dict] = {}


def _demo_notebooks(root: Path) -> list[str]:
    names = sorted(f"demos/{p.name}" for p in (root / "demos").glob("*.ipynb"))
    assert names, f"no demo notebooks in {root / 'demos'}"
    return names


def _check_demo(lab, browser, name: str) -> None:
    base, token, _ = lab
    started = time.perf_counter()
    browser.get_log("browser")  # forget what earlier pages logged
    _open(browser, base, token, name)
    _run_all(browser, name, 900)
    _wait(
        browser,
        120,
        lambda d: d.execute_script(
            "const i = document.querySelector('.qlearn-demo img'); return i && i.naturalWidth > 0;"
        ),
        f"{name}: the demo's figure never appeared",
    )
    time.sleep(1.0)  # MathJax typesetting and the last layout pass
    _check_rendered(browser, name)
    browser.execute_script("document.querySelector('.qlearn-demo').scrollIntoView({block: 'start'});")
    time.sleep(0.3)
    _shot(browser, name + "-default")
    default = _measure(browser)
    record: dict = {"default layout": default}
    MEASURED[name] = record

    # The one lecture-view action: the demo's own button.
    browser.find_element(By.CSS_SELECTOR, ".qlearn-demo .qlearn-lecture-button").click()
    _wait(
        browser,
        10,
        lambda d: d.execute_script(
            "return document.fullscreenElement === document.querySelector('.qlearn-demo');"
        ),
        f"{name}: the lecture-view button did not show the demo full screen",
    )
    time.sleep(0.8)  # the layout at the new width, images rescaled
    _shot(browser, name + "-lecture")
    lecture = _measure(browser)
    record["lecture view"] = lecture
    moves: list = []
    record["moves"] = moves
    problems = []
    controls = _controls(browser)
    assert controls, f"{name}: no controls found"
    for kind, index, label in controls:
        try:
            _check_control(browser, name, kind, index, label, moves)
        except (AssertionError, pytest.fail.Exception) as exc:
            problems.append(str(exc).split("\nassert ")[0])
    _check_rendered(browser, name)
    _shot(browser, name + "-lecture-moved")
    browser.find_element(By.CSS_SELECTOR, ".qlearn-demo .qlearn-lecture-button").click()
    _wait(
        browser,
        10,
        lambda d: d.execute_script("return document.fullscreenElement === null;"),
        f"{name}: the button did not leave the lecture view",
    )
    errors = _console_errors(browser)
    TIMES[name] = time.perf_counter() - started
    _record()

    assert not errors, f"{name}: browser console errors:\n" + "\n".join(errors)
    # The default layout: usable, if small.
    assert default["demo_width"] <= default["view_width"], f"{name}: the demo is wider than the notebook"
    assert not default["cut_labels"], f"{name}: labels cut off: {default['cut_labels']}"
    assert not default["overflow_x"], f"{name}: the output scrolls sideways: {default['overflow_x']}"
    assert not default["buttons_without_tooltip"], (
        f"{name}: buttons without a tooltip: {default['buttons_without_tooltip']}"
    )
    at_end = [
        s["label"] for s in default["sliders"] if not s["disabled"] and s["now"] in (s["min"], s["max"])
    ]
    assert not at_end, f"{name}: sliders start at an end stop (a drag one way does nothing): {at_end}"
    for view in (default, lecture):
        if view["formula_height"] is not None:
            assert view["formula_height"] < 2.4 * view["formula_font_px"], (
                f"{name}: the title's formula takes {view['formula_height']:.0f} px: it wraps"
            )
    # The lecture view: legible from the back row.
    assert lecture["fullscreen"]
    assert lecture["min_text_screen_px"] >= MIN_TEXT_PX, (
        f"{name}: smallest figure text {lecture['min_text_screen_px']:.1f} px in lecture view"
    )
    assert lecture["demo_scroll_height"] <= lecture["demo_client_height"] + 1, (
        f"{name}: the lecture view scrolls ({lecture['demo_scroll_height']} > {lecture['demo_client_height']} px)"
    )
    assert not lecture["cut_labels"], f"{name}: labels cut off in lecture view: {lecture['cut_labels']}"
    short = [f"{s['label']} {s['track']:.0f} px" for s in lecture["sliders"] if s["track"] < MIN_TRACK_PX]
    assert not short, f"{name}: slider tracks shorter than {MIN_TRACK_PX:g} px in lecture view: {short}"
    assert not problems, "\n".join(problems)


def _check_notebook(lab, browser, name: str) -> None:
    base, token, _ = lab
    started = time.perf_counter()
    browser.get_log("browser")
    _open(browser, base, token, name)
    _run_all(browser, name, 900)
    time.sleep(1.0)
    _check_rendered(browser, name)
    _shot(browser, name)
    errors = _console_errors(browser)
    TIMES[name] = time.perf_counter() - started
    _record()
    assert not errors, f"{name}: browser console errors:\n" + "\n".join(errors)


@pytest.mark.notebook
@pytest.mark.timeout(4800)  # a hang guard only: on a loaded 2-core machine a demo can take minutes
def test_demos_and_notebook_01_in_a_real_browser(lab, browser):
    """One test, so that one JupyterLab and one Chromium serve every page (under xdist, separate
    tests could land on separate workers, each starting its own). Every page is checked even if
    an earlier one fails; the failures are reported together."""
    shutil.rmtree(ARTIFACTS, ignore_errors=True)  # this run's screenshots only
    base, token, root = lab
    # The course's JupyterLab default is in force: no news pop-up for a new user.
    with urllib.request.urlopen(
        f"{base}/lab/api/settings/@jupyterlab/apputils-extension:notification?token={token}", timeout=30
    ) as reply:
        schema = json.load(reply)["schema"]
    assert schema["properties"]["fetchNews"]["default"] == "false", schema["properties"]["fetchNews"]
    started = time.perf_counter()
    problems = []
    for name in _demo_notebooks(root):
        try:
            _check_demo(lab, browser, name)
        except (AssertionError, pytest.fail.Exception) as exc:
            problems.append(str(exc).split("\nassert ")[0])
    for name in NOTEBOOKS:
        try:
            _check_notebook(lab, browser, name)
        except (AssertionError, pytest.fail.Exception) as exc:
            problems.append(str(exc).split("\nassert ")[0])
    TIMES["all pages"] = time.perf_counter() - started
    _record()
    assert not problems, "\n".join(problems)


def _record() -> None:
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    (ARTIFACTS / "measurements.json").write_text(
        json.dumps({"seconds": TIMES, "demos": MEASURED}, indent=1, ensure_ascii=False)
    )

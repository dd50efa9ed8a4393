"""Screenshots of the web page for the README and docs/service.md, taken in headless chromium.

    python -m bench.screenshots [--out docs/figures] [--chromium /usr/bin/chromium]

Starts the service on a fresh data directory (two workers), submits what a user would see
first — the thesis's table-1 sweep in faithful mode (12 runs of 1 s), the thesis scene at
40 kPa with a picture at each interval end, and a run whose step is too large, which fails —
and photographs the run list, a run, the sweep beside the thesis, the submit form with a
bad value at its field, and a run on a phone's width.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
import time
from pathlib import Path

from snoflo.service.client import Client
from snoflo.service.demo import sweep_request
from snoflo.service.server import Service, free_port
from snoflo.service.settings import Settings
from snoflo.service.thesis import thesis_table


def wait_all(client: Client, ids: list[str], timeout: float = 600) -> None:
    deadline = time.time() + timeout
    while time.time() < deadline:
        states = [client.get(f"/runs/{i}")["status"] for i in ids]
        if all(s in ("completed", "failed", "cancelled") for s in states):
            return
        time.sleep(0.5)
    raise TimeoutError("the runs did not finish")


def submit_scenes(client: Client) -> dict[str, str]:
    overburdens = [t["overburden_pa"] for t in thesis_table("thesis-table1")]
    sweep = client.post("/sweeps", sweep_request("faithful", 1.0, overburdens))
    dense = dict(sweep_request("faithful", 1.0, [40000])["base"])
    dense["drive"] = {**dense["drive"], "overburden": 40000}
    dense["run"] = {**dense["run"], "picture_every_interval": True}
    run = client.post("/runs", dense)
    too_coarse = {
        "numerics": {"dt": 4e-6, "check_stability": False},
        "drive": {"overburden": 40000},
    }
    failed = client.post("/runs", too_coarse)
    wait_all(client, [*sweep["runs"], run["id"], failed["id"]])
    return {"sweep": sweep["id"], "run": run["id"], "failed": failed["id"]}


def photograph(url: str, ids: dict[str, str], out: Path, chromium: str) -> list[Path]:
    from playwright.sync_api import sync_playwright

    shots = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1280, "height": 860})

        def shot(name: str, full: bool = False) -> None:
            page.evaluate("document.querySelectorAll('img').forEach(i => i.loading = 'eager')")
            page.wait_for_function(
                "() => [...document.images].every(i => i.complete && i.naturalWidth > 0)"
            )
            page.wait_for_load_state("networkidle")
            page.evaluate("window.scrollTo(0, 0)")
            path = out / f"web_{name}.png"
            page.screenshot(path=path, full_page=full)
            shots.append(path)

        page.goto(f"{url}/#/runs")
        page.locator("#runs-table tbody tr").first.wait_for()
        shot("runs")
        page.goto(f"{url}/#/runs/{ids['run']}")
        page.locator("#interval-table").wait_for()
        page.locator("#run-picture img").wait_for()
        shot("run", full=True)
        page.goto(f"{url}/#/sweeps/{ids['sweep']}")
        page.locator("#sweep-table").wait_for()
        shot("sweep", full=True)
        page.goto(f"{url}/#/submit")
        page.get_by_role("button", name="Thesis scene", exact=False).click()
        page.get_by_label("overburden [Pa]", exact=True).fill("-2000")
        page.get_by_role("button", name="Submit run").click()
        page.locator("#e-f-drive-overburden:not(:empty)").wait_for()
        page.locator("#f-drive-overburden").scroll_into_view_if_needed()
        page.wait_for_timeout(300)
        path = out / "web_submit.png"
        page.screenshot(path=path)
        shots.append(path)
        phone = browser.new_page(viewport={"width": 390, "height": 844}, device_scale_factor=2)
        phone.goto(f"{url}/#/runs/{ids['failed']}")
        phone.locator("#run-error .error-box").wait_for()
        path = out / "web_phone.png"
        phone.screenshot(path=path)
        shots.append(path)
        browser.close()
    return shots


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/figures")
    parser.add_argument("--chromium", default=shutil.which("chromium") or "/usr/bin/chromium")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    settings = Settings(data_dir=Path(tempfile.mkdtemp(prefix="snoflo-shots-")), workers=2)
    service = Service(settings, port=free_port())
    service.start()
    try:
        ids = submit_scenes(Client(service.url))
        for path in photograph(service.url, ids, out, args.chromium):
            print(f"wrote {path}")
    finally:
        service.stop()


if __name__ == "__main__":
    main()

"""Screenshot of the dashboard during a failing loop (docs/figures/dashboard.png).

    GOUGE_BUILD_DIR=build build/venv/bin/python bench/dashboard_screenshot.py [--out PNG]

Starts a server on default-wet, opens the dashboard in headless Chromium,
and runs setup B coarsely through an ordinary Client (tau = 0.2·sigma_n,
P_inj stepped up by 0.05·sigma_n every 400 t0 until the layer fails, then
down until it arrests) while the page watches; the picture is taken at the
end, so the plots show the whole loop.
"""
import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))  # dashboard_fixtures
sys.path.insert(0, str(ROOT / "client_py"))

from dashboard_fixtures import chromium, dashboard_process  # noqa: E402
from gouge import Server  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "figures" / "dashboard.png"))
    parser.add_argument("--scene", default="default-wet")
    args = parser.parse_args()
    with Server(scene=args.scene) as server, server.client(timeout=30) as c, \
            dashboard_process(server.endpoint) as url:
        browser = chromium(1640, 1250)
        try:
            browser.get(url)
            time.sleep(2)
            sigma_n = c.query().sigma_n
            c.set_load(tau=0.2 * sigma_n)
            c.run(until="arrest", max_duration=4000.0)  # the freshly loaded layer settles first
            failed = False
            p = 0.2
            while not failed and p < 0.9:
                c.set_load(p_inj=p * sigma_n)
                r = c.run(duration=400.0, until=["failure"])
                failed = r.reason == "condition:failure"
                if failed:
                    c.run(duration=300.0)
                    break
                p = round(p + 0.05, 6)  # no round-off in the loads set
            print(f"failure at P_inj = {p:.2f}·sigma_n" if failed else "no failure", flush=True)
            while failed and p > 0:
                p = round(p - 0.05, 6)
                c.set_load(p_inj=max(p, 0.0) * sigma_n)
                r = c.run(duration=400.0)
                if abs(c.query().velocity) < 1e-5:
                    break
            time.sleep(4)  # the page's next layer snapshot
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            browser.save_screenshot(args.out)
            print(f"wrote {args.out}")
        finally:
            browser.quit()


if __name__ == "__main__":
    main()

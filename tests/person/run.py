#!/usr/bin/python3
"""Runs one person-driven case against the real needlesteer-console (see README.md here).

  /usr/bin/python3 tests/person/run.py --console build/ci/app/needlesteer-console --case procedure
      [--size 1280x800] [--screenshots DIR] [--artifacts DIR] [--timeout 240]

Exit 0 when the case passed; 1 with the reason, the accessibility tree and a screenshot (in the
artifacts directory) when it failed; 2 on bad arguments or a desktop that would not start."""

import argparse
import os
import signal
import sys
import time
import traceback

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from desktop import Desktop, DesktopError  # noqa: E402

CASES = ("procedure", "estop", "clutch", "unreachable", "layout", "images", "navigation", "tree")


# The layout case at two sizes; the images case on two 1280x800 screens side by side (the console
# on the left, the Images window on the right, as on a console with a second screen), and the
# navigation case so (the Navigation plans window on the right).
DEFAULT_SIZES = {"layout": [(1024, 640), (1920, 1080)], "images": [(2560, 800)], "navigation": [(2560, 800)]}


def parse_size(text):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--size '{text}': expected WIDTHxHEIGHT, e.g. 1280x800")
    if not (640 <= w <= 4096 and 480 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"--size '{text}': width 640-4096, height 480-4096")
    return w, h


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--console", required=True, help="the needlesteer-console binary")
    ap.add_argument("--case", required=True, choices=CASES)
    ap.add_argument("--size", type=parse_size, default=None,
                    help="screen size (default 1280x800; the layout case runs 1024x640 and 1920x1080, images 2560x800)")
    ap.add_argument("--screenshots", help="save a screenshot of every step into this directory")
    ap.add_argument("--artifacts", help="where a failure leaves its tree dump, screenshot and logs "
                                        "(default: person-<case>-failure in the working directory)")
    ap.add_argument("--timeout", type=float, default=240, help="the whole case, seconds")
    args = ap.parse_args()
    if not os.access(args.console, os.X_OK):
        ap.error(f"--console '{args.console}': not an executable file")
    args.console = os.path.abspath(args.console)
    artifacts = os.path.abspath(args.artifacts or f"person-{args.case}-failure")
    shots = os.path.abspath(args.screenshots) if args.screenshots else None

    def on_alarm(signum, frame):
        raise TimeoutError(f"the case took longer than --timeout {args.timeout:.0f} s")

    signal.signal(signal.SIGALRM, on_alarm)
    signal.signal(signal.SIGTERM, lambda s, f: sys.exit("person: terminated"))
    signal.alarm(int(args.timeout))
    start = time.monotonic()
    sizes = [args.size] if args.size else DEFAULT_SIZES.get(args.case, [(1280, 800)])
    try:
        for size in sizes:
            run_one(args, size, artifacts, shots)
    except DesktopError as e:
        print(f"person: {args.case}: the test desktop did not work: {e}", file=sys.stderr)
        return 2
    except Exception as e:  # the failure, with its context already saved by run_one
        print(f"person: {args.case}: FAILED after {time.monotonic() - start:.1f} s: {e}", file=sys.stderr)
        print(f"person: tree, screenshot and logs in {artifacts}", file=sys.stderr)
        return 1
    finally:
        signal.alarm(0)
    print(f"person: {args.case}: passed in {time.monotonic() - start:.1f} s")
    return 0


def run_one(args, size, artifacts, shots):
    w, h = size
    desk = Desktop(w, h)
    person = None
    failed = False
    try:
        desk.start()
        desk.export_env()
        import cases  # after export_env: pyatspi connects to this desktop's bus
        from person import Person

        def log(msg):
            print(f"[{time.monotonic():9.2f}] {msg}", flush=True)

        sub = os.path.join(shots, f"{w}x{h}") if shots and len(args_sizes(args)) > 1 else shots
        person = Person(desk, "needlesteer-console", log, sub)
        getattr(cases, "case_" + args.case)(person, desk, args.console)
    except BaseException:
        failed = True
        traceback.print_exc()
        save_failure(desk, person, artifacts, f"{w}x{h}")
        raise
    finally:
        desk.keep_dir = os.path.join(artifacts, f"{w}x{h}", "logs") if failed else None
        desk.stop()


def args_sizes(args):
    return [args.size] if args.size else ([1, 2] if args.case == "layout" else [1])


def save_failure(desk, person, artifacts, tag):
    where = os.path.join(artifacts, tag)
    os.makedirs(where, exist_ok=True)
    try:
        desk.screenshot(os.path.join(where, "screen.png"))
    except Exception as e:
        print(f"person: no screenshot: {e}", file=sys.stderr)
    if person is not None and person.app is not None:
        try:
            person.dump(os.path.join(where, "tree.txt"))
            print(f"person: accessibility tree at the failure:\n{open(os.path.join(where, 'tree.txt')).read()}",
                  file=sys.stderr)
        except Exception as e:
            print(f"person: no tree dump: {e}", file=sys.stderr)
    console_log = desk.log_of("console")
    if console_log:
        print(f"person: the console's output (last 3000 characters):\n{console_log[-3000:]}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())

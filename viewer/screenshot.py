"""Saves a picture of the native Rerun viewer once it has loaded and drawn a recording.

    python viewer/screenshot.py RERUN FILE.rrd OUT.png

Run under an X server (viewer/screenshot.sh starts one with xvfb-run). The viewer opens FILE and
listens for the SDK on a free port; screenshots are asked for over that port (rerun's
ViewerClient) every two seconds until two in a row are the same picture: the file is loaded,
the plots have fitted their ranges and the start-up notices have faded. `rerun --screenshot-to`
takes its picture after a fixed number of frames instead, which for a large file (compare's
four runs, 57 MB) is while it still loads.
"""

import os
import signal
import socket
import subprocess
import sys
import time


# How long the picture may take to settle (s), after at most 60 s for the viewer to start; with
# the viewer's stop, within screenshot.sh's 330 s.
SETTLE_S = 200


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop(viewer: subprocess.Popen) -> None:
    """Ends the viewer's process group: SIGTERM, then SIGKILL after 10 s."""
    for sig, wait in ((signal.SIGTERM, 10), (signal.SIGKILL, 10)):
        try:
            os.killpg(viewer.pid, sig)
        except OSError:
            return
        try:
            viewer.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def main() -> int:
    # A SIGTERM (the `timeout` in screenshot.sh) unwinds through `finally`, which ends the viewer.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    if len(sys.argv) != 4:
        print("usage: screenshot.py RERUN FILE.rrd OUT.png", file=sys.stderr)
        return 2
    rerun, rrd, out = sys.argv[1:]
    from rerun.experimental import ViewerClient

    port = free_port()
    viewer = subprocess.Popen(
        [rerun, "--window-size", "1920x1080", "--port", str(port), rrd],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        client = None
        deadline = time.monotonic() + 60
        while client is None:
            try:
                client = ViewerClient.connect(f"rerun+http://127.0.0.1:{port}/proxy")
            except Exception:
                if time.monotonic() > deadline or viewer.poll() is not None:
                    print(f"error: {rrd}: the viewer did not start", file=sys.stderr)
                    return 1
                time.sleep(0.5)
        previous = None
        tmp = out + ".tmp.png"
        deadline = time.monotonic() + SETTLE_S
        while time.monotonic() < deadline:
            time.sleep(2)
            if viewer.poll() is not None:
                print(f"error: {rrd}: the viewer exited ({viewer.returncode})", file=sys.stderr)
                return 1
            if os.path.exists(tmp):
                os.remove(tmp)
            try:
                client.save_screenshot(os.path.abspath(tmp))
            except Exception as e:  # the viewer may not take requests while it starts
                print(f"screenshot request: {e}", file=sys.stderr)
                continue
            for _ in range(100):
                if os.path.exists(tmp) and os.path.getsize(tmp) > 0:
                    break
                time.sleep(0.1)
            else:
                continue
            time.sleep(0.3)  # the file is written whole
            with open(tmp, "rb") as f:
                picture = f.read()
            if picture == previous:
                os.replace(tmp, out)
                return 0
            previous = picture
        print(f"error: {rrd}: the viewer's picture did not settle in {SETTLE_S} s", file=sys.stderr)
        return 1
    finally:
        stop(viewer)


if __name__ == "__main__":
    sys.exit(main())

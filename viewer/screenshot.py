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


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> int:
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
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline:
            time.sleep(2)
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
        print(f"error: {rrd}: the viewer's picture did not settle in 240 s", file=sys.stderr)
        return 1
    finally:
        try:
            os.killpg(viewer.pid, signal.SIGTERM)
        except OSError:
            pass
        viewer.wait(timeout=30)


if __name__ == "__main__":
    sys.exit(main())

"""A lockstep client that misbehaves on purpose, for tests/lockstep.rs: the example client's
frames with the valves closed (so that a closing timeout action changes nothing but the
counts), and at one tick it stalls, sends garbage or hangs up.

    python tests/lockstep/misbehave.py ADDR (--stall-at K [--stall-ticks N] | --garbage-at K | --close-at K | --ahead-at K)
"""

import argparse
import pathlib
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "examples" / "python"))
import socket_client as sc  # noqa: E402

p = argparse.ArgumentParser()
p.add_argument("address")
p.add_argument("--stall-at", type=int)
p.add_argument("--stall-ticks", type=int, default=4)
p.add_argument("--garbage-at", type=int)
p.add_argument("--close-at", type=int)
p.add_argument("--ahead-at", type=int)
p.add_argument("--command", type=float, default=0.0)
a = p.parse_args()

sock = sc.connect(a.address)
link = sc.Binary(sock)
kind, _, hello = link.read()
n = len(hello["commands"])
while True:
    kind, tick, obs = link.read()
    if kind == sc.END:
        print(obs["status"])
        sys.exit(0)
    if tick == a.garbage_at:
        sock.sendall(b"GET / HTTP/1.1\r\nHost: boomlab\r\n\r\n")
        time.sleep(1.0)
        sys.exit(0)
    if tick == a.close_at:
        sock.close()
        sys.exit(0)
    if tick == a.stall_at:
        # Stall until the run has timed out on this tick and the next stall_ticks − 1 (each
        # timeout sends the next observation), then answer them all, late, and go on: exactly
        # stall_ticks timeouts, whatever the machine's load.
        late = [tick]
        while len(late) <= a.stall_ticks:
            kind, t, _ = link.read()
            if kind == sc.END:
                print("end during the stall")
                sys.exit(0)
            late.append(t)
        for t in late:
            link.command(t, [a.command] * n)
        continue
    link.command(tick + 1 if tick == a.ahead_at else tick, [a.command] * n)

#!/usr/bin/env python3
"""Smallest liftmpc Python client: defines an OCP on a running liftmpc-service,
watches its solutions with a callback and runs a few RTI steps from the
definition's x_init with numpy arrays.

    liftmpc-service --domain 5 &
    PYTHONPATH=build/python python3 python/examples/solve.py --domain 5 examples/chain4.json

Exit codes: 0 ok, 1 the service rejected the OCP / a step failed / timeout, 2 usage.
"""
import argparse
import sys

import numpy as np

import liftmpc


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("definition", help="OCP definition (JSON file, docs/ocp.md)")
    ap.add_argument("--domain", type=int, default=0, help="DDS domain id (default: %(default)s)")
    ap.add_argument("--transport", default="both", choices=["both", "shm", "udp", "profile"],
                    help="DDS transport (default: %(default)s)")
    ap.add_argument("--steps", type=int, default=5, help="RTI steps (default: %(default)s)")
    ap.add_argument("--version", action="version", version=f"liftmpc (Python) {liftmpc.__version__}")
    args = ap.parse_args()

    definition = liftmpc.load_definition(args.definition)
    received = []
    try:
        with liftmpc.Client(args.domain, transport=args.transport) as client:
            st = client.define(definition)
            print(f"{st['ocp_id']}: {st['code']}, dims {st['dims']}")
            x0 = np.asarray(definition["x_init"], dtype=float)
            with client.subscribe(st["ocp_id"], lambda s: received.append(s.sequence)):
                for _ in range(args.steps):
                    sol = client.solve(st["ocp_id"], x0)
                    print(f"#{sol.sequence}: u0 = {np.array2string(sol.u0, precision=5)}  "
                          f"U {sol.U.shape}, X {sol.X.shape}, feedback {sol.stats['feedback_us']:.1f} us")
            client.remove(st["ocp_id"])
    except liftmpc.DefinitionError as e:
        print(f"rejected: {e.field}: {e.reason}", file=sys.stderr)
        return 1
    except (liftmpc.SolveError, liftmpc.TimeoutError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    print(f"callback saw {len(received)} solutions")
    return 0


if __name__ == "__main__":
    sys.exit(main())

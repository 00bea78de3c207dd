#!/usr/bin/env python3
"""A sine torque T0 + Ta·sin(2π·f·t + φ) on the plant's simulated time t, served with
resonant_eha.serve. T0 and Ta change live (``hil tune set mean-torque-nm=...``).

--record FILE writes, at exit, one line per answered sample and its command, in order:
    S,<seq>,<applied_torque_nm>,<flags>      the sample answered (as received)
    <answers_seq>,<torque_demand_nm>         the command sent for it
Floats are written with repr() (they read back bit-exact). Samples skipped (a newer one was
waiting) or refused (non-finite) have no lines; the summary counts them.
"""

import argparse
import math
import os
import sys

import resonant_eha


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--mean-torque-nm", type=float, default=1.0)
    p.add_argument("--torque-amplitude-nm", type=float, default=0.5)
    p.add_argument("--torque-phase-deg", type=float, default=0.0)
    p.add_argument("--freq-hz", type=float, default=20.0)
    p.add_argument("--record", metavar="FILE", help="write samples and commands to FILE at exit")
    p.add_argument("--record-capacity", type=int, default=1_000_000, help="most samples recorded")
    p.add_argument("--cpu", type=int, help="pin this process to one CPU (as the plant's --cpu)")
    args = p.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})

    # The drive's limits bound what hil tune may set (the plant refuses beyond its own).
    t0 = resonant_eha.Parameter("mean-torque-nm", args.mean_torque_nm, -18.0, 18.0, unit="N*m")
    ta = resonant_eha.Parameter("torque-amplitude-nm", args.torque_amplitude_nm, 0.0, 18.0, unit="N*m")
    w, phi = 2 * math.pi * args.freq_hz, math.radians(args.torque_phase_deg)
    log = [None] * (2 * args.record_capacity if args.record else 0)
    n = 0

    def step(s):
        nonlocal n
        torque = t0.value + ta.value * math.sin(w * s.sim_time_s + phi)
        if n < len(log):
            log[n] = (s.seq, s.applied_torque_nm, s.flags)
            log[n + 1] = (s.seq, torque)
            n += 2
        return torque

    summary = resonant_eha.serve(step, mode="sine", parameters=[t0, ta])
    if args.record:
        with open(args.record, "w") as f:
            f.writelines(
                f"S,{r[0]},{r[1]!r},{r[2]}\n" if len(r) == 3 else f"{r[0]},{r[1]!r}\n" for r in log[:n]
            )
    print(
        f"controller: {summary['commands_sent']} commands for {summary['samples_received']} samples "
        f"({summary['samples_lost']} lost, {summary['samples_skipped']} skipped)",
        file=sys.stderr,
    )


if __name__ == "__main__":
    main()

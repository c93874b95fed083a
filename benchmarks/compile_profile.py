"""Which compiled functions a command compiles, and how long each takes.

Run from the repository root (not a pytest test), best with an empty cache::

    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/compile_profile.py reproduce --out /tmp/x
    NUMBA_CACHE_DIR=$(mktemp -d) python benchmarks/compile_profile.py --json r.json reproduce

Runs ``aeroguide ARGS...`` in this process with a listener on numba's ``numba:compile``
events and prints one row per compiled specialisation: the dispatcher, its argument types,
the inclusive seconds (with the functions it compiled on the way), the exclusive seconds
(without them) and the share of the command's wall time. The same function compiled for two
signatures shows as two rows: a duplicated specialisation. ``--json PATH`` (before the
command's own arguments, which may have a ``--json`` of their own) writes the rows. Everything
compiles in this process (``AEROGUIDE_COMPILE_AHEAD=0``: no compile-ahead child,
:mod:`aeroguide.runtime.compile_ahead`), so the CPU seconds add up to the whole compilation.
"""

from __future__ import annotations

import json
import os
import sys
import time


def profile(argv: list[str]) -> tuple[list[dict], float, float]:
    """Run ``aeroguide argv``; return (compile rows, wall seconds, CPU seconds).

    Times are CPU seconds of the process (:func:`time.process_time`; numba compiles on one
    thread at a time), which a loaded machine stretches far less than wall time.

    Each row: ``function``, ``args``, ``inclusive_s``, ``exclusive_s`` and ``passes`` (the
    exclusive seconds of each compiler pass of this specialisation, largest first).
    """
    from numba.core import event

    rows: list[dict] = []
    stack: list[dict] = []  # open compile and pass frames

    class Listener(event.Listener):
        def on_start(self, ev):
            stack.append({"t0": time.process_time(), "child": 0.0, "ev": ev, "passes": {}})

        def on_end(self, ev):
            top = stack.pop()
            total = time.process_time() - top["t0"]
            if stack:
                stack[-1]["child"] += total
            own = total - top["child"]
            if ev.kind == "numba:run_pass":
                for fr in reversed(stack):  # the compile this pass belongs to
                    if fr["ev"].kind == "numba:compile":
                        name = ev.data["name"]
                        fr["passes"][name] = fr["passes"].get(name, 0.0) + own
                        fr.setdefault("pass_own", 0.0)
                        fr["pass_own"] += own
                        break
                return
            disp = ev.data["dispatcher"]
            rows.append(
                {
                    "function": f"{disp.py_func.__module__}.{disp.py_func.__qualname__}",
                    "args": ", ".join(str(a) for a in ev.data["args"]),
                    "inclusive_s": total,
                    "exclusive_s": own + top.get("pass_own", 0.0),
                    "passes": dict(sorted(top["passes"].items(), key=lambda kv: -kv[1])),
                }
            )

    listener = Listener()
    os.environ["AEROGUIDE_COMPILE_AHEAD"] = "0"  # every function compiled here, to be listed
    t0 = time.perf_counter()
    c0 = time.process_time()
    with event.install_listener("numba:compile", listener):
        with event.install_listener("numba:run_pass", listener):
            from aeroguide.cli import app

            try:
                app(argv, standalone_mode=False)
            except SystemExit:
                pass
    return rows, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    argv = sys.argv[1:]
    out = None
    if argv[:1] == ["--json"]:
        out = argv[1]
        del argv[:2]
    rows, wall, cpu = profile(argv)
    rows.sort(key=lambda r: -r["exclusive_s"])
    total = sum(r["exclusive_s"] for r in rows)
    print(
        f"aeroguide {' '.join(argv)}: wall {wall:.2f} s, CPU {cpu:.2f} s, compiling "
        f"{total:.2f} CPU s ({len(rows)} specialisations); load {os.getloadavg()[0]:.1f}"
    )
    print("   excl    incl  %CPU  (CPU seconds)")
    seen: dict[str, int] = {}
    for r in rows:
        seen[r["function"]] = seen.get(r["function"], 0) + 1
    for r in rows:
        dup = "  DUPLICATE" if seen[r["function"]] > 1 else ""
        share = 100 * r["exclusive_s"] / cpu
        print(f"{r['exclusive_s']:7.2f} {r['inclusive_s']:7.2f} {share:5.1f}"
              f"  {r['function']}({r['args'][:100]}){dup}")  # fmt: skip
        if r["exclusive_s"] > 0.5:
            top = ", ".join(f"{k} {v:.2f}" for k, v in list(r["passes"].items())[:5])
            print(f"{'':21}passes: {top}")
    if out:
        with open(out, "w") as f:
            json.dump({"argv": argv, "wall_s": wall, "cpu_s": cpu, "rows": rows}, f, indent=2)


if __name__ == "__main__":
    main()

"""The live window's pace: simulated seconds per wall second, of its controller or of the window.

    python benchmarks/live_pace.py [SCENE] [--dp 0.02] [--rounds 6] [--budget 1.0] [--schemes]
    xvfb-run -s "-screen 0 1280x800x24" python benchmarks/live_pace.py --window [--frames 40] [--fps 20]

Builds the live window's `Controller` for the scene (variation 1 by default) and, in one
process and alternating round by round, lets it step for `--budget` wall seconds as it does
(`Solver.advance`: several steps a launch) and made to take one step at a time
(`Solver.step`, what it did before), each round from the same state at t = 0.5 s.  Prints
each way's simulated seconds per wall second (median over the rounds) and their ratio; the
drawing's own cost on software Vulkan is what `--window` measures (31-51 ms a frame, README).  With
`--schemes`, two controllers instead, one a scheme (`time.scheme` wcsph and dfsph), each
stepping as the window does, alternating round by round from t = 0.5 s.  With `--window`, the
window itself (`LiveWindow`, GGUI: needs a display and Vulkan) for both schemes, one window
whose controller is swapped round by round: each round runs `--frames` frames from the state
just past t = 0.5 s and prints the readout (sim/wall of the frame's steps, the number the
window shows), the window's own pace with its drawing (the simulated seconds the round added
over its wall time), its frames a second, and the milliseconds a frame of its drawing as the window measures it
(widgets, drawing calls and `window.show()`, which renders the frame: on software Vulkan,
the most of it) and of `show()` alone.  The window steps beside `show()` where it pays
(`LiveWindow.overlapping`: DFSPH on CPU) and takes turns otherwise; with `--turns`, each
scheme both ways, the rounds alternating.  Figures are printed, never asserted.
"""
import argparse
import statistics
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene", nargs="?", default=str(ROOT / "scenes" / "sloshing_v1.toml"))
    ap.add_argument("--dp", type=float, default=0.02)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--budget", type=float, default=1.0)
    ap.add_argument("--schemes", action="store_true", help="WCSPH against DFSPH, both as the window steps")
    ap.add_argument("--window", action="store_true", help="WCSPH against DFSPH in the window, drawing included")
    ap.add_argument("--frames", type=int, default=40, help="--window: frames a round")
    ap.add_argument("--fps", type=float, default=20.0, help="--window: the window's frame rate (as tisph live --fps)")
    ap.add_argument("--turns", action="store_true", help="--window: also the steps and the drawing taking turns "
                                                         "(the window on a GPU) against overlapped (on CPU)")
    args = ap.parse_args()
    from tisph import backend

    backend.init("cpu", "f64")
    if args.schemes:
        return schemes(args)
    if args.window:
        return window(args)
    from tisph.config import load_settings
    from tisph.live.controller import Controller

    c = Controller(load_settings(args.scene, {"resolution.dp": args.dp}))
    solver = c.solver
    while solver.t < 0.5:  # past the start, and every kernel compiled on the way
        c.advance(1.0)
    start = solver.save_state()
    fused = solver.advance

    def one_by_one(t_stop=None, max_steps=None):
        return solver.step()

    pace = {"advance": [], "step": []}
    for _ in range(args.rounds):
        for way in pace:
            solver.advance = fused if way == "advance" else one_by_one
            solver.load_state(start)
            c.series_t.clear()
            c.series_eta.clear()
            c.advance(args.budget)
            pace[way].append(c.stats().sim_per_wall)
    solver.advance = fused
    print(f"{Path(args.scene).name} at dp = {args.dp:g} ({solver.n_particles} particles), {args.rounds} rounds "
          f"of {args.budget:g} s:")
    for way, values in pace.items():
        print(f"  {way:8s} sim/wall median {statistics.median(values):.4f}  (all: "
              f"{', '.join(f'{v:.4f}' for v in values)})")
    print(f"  ratio    {statistics.median(pace['advance']) / statistics.median(pace['step']):.2f}x")


def scheme_controllers(args) -> tuple[dict, dict]:
    """A live `Controller` for each scheme, run to t = 0.5 s (every kernel compiled on the way),
    and its state there."""
    from tisph.config import load_settings
    from tisph.live.controller import Controller

    controllers, starts = {}, {}
    for scheme in ("wcsph", "dfsph"):
        c = controllers[scheme] = Controller(load_settings(args.scene, {"resolution.dp": args.dp,
                                                                        "time.scheme": scheme}))
        while c.solver.t < 0.5:
            c.advance(1.0)
        starts[scheme] = c.solver.save_state()
    return controllers, starts


def rewind(c, start: dict) -> None:
    """Back to the saved state, the plot's series cleared."""
    c.solver.load_state(start)
    c.series_t.clear()
    c.series_eta.clear()


def schemes(args) -> None:
    controllers, starts = scheme_controllers(args)
    pace = {scheme: [] for scheme in controllers}
    for _ in range(args.rounds):
        for scheme, c in controllers.items():
            rewind(c, starts[scheme])
            c.advance(args.budget)
            pace[scheme].append(c.stats().sim_per_wall)
    print(f"{Path(args.scene).name} at dp = {args.dp:g}, the live controller without drawing, {args.rounds} "
          f"rounds of {args.budget:g} s from t = 0.5 s:")
    for scheme, values in pace.items():
        print(f"  {scheme} sim/wall median {statistics.median(values):.4f}  (all: {', '.join(f'{v:.4f}' for v in values)})")
    print(f"  ratio {statistics.median(pace['dfsph']) / statistics.median(pace['wcsph']):.2f}x")


def window(args) -> None:
    import time

    from tisph.live.window import LiveWindow

    controllers, starts = scheme_controllers(args)
    modes = ("overlapped", "turns") if args.turns else ("as the window runs",)
    colours = {}
    win = LiveWindow(controllers["wcsph"], fps=args.fps)
    runs = [(scheme, mode) for scheme in controllers for mode in modes]
    figures = {run: {"readout": [], "pace": [], "draw_ms": [], "show_ms": [], "fps": []} for run in runs}
    for r in range(args.rounds + 1):  # round 0 compiles each scheme's drawing: not counted
        for scheme, mode in runs if r % 2 == 0 else runs[::-1]:
            c = controllers[scheme]
            win.join()
            win.c, win._particles, win._stepped_at = c, colours.get(scheme), None
            win.show_s, win.calls_s = 0.0, 0.0
            if args.turns:  # both ways, whichever the window would take (`LiveWindow.overlapping`)
                win.overlapping = (lambda: True) if mode == "overlapped" else (lambda: False)
            rewind(c, starts[scheme])
            sim0 = c.solver.t  # where the warm-up stopped, past 0.5 s
            readouts, draws, shows, t0 = [], [], [], time.perf_counter()
            for _ in range(args.frames):
                win.frame()
                win.show()
                shows.append(win.show_s)
                readouts.append(c.stats().sim_per_wall)
                draws.append(win.draw_s)
            win.join()
            colours[scheme] = win._particles
            if r:
                f = figures[scheme, mode]
                f["readout"].append(statistics.median(readouts))
                wall = time.perf_counter() - t0
                f["pace"].append((c.solver.t - sim0) / wall)
                f["fps"].append(args.frames / wall)
                f["draw_ms"].append(1e3 * statistics.median(draws))
                f["show_ms"].append(1e3 * statistics.median(shows))
    print(f"{Path(args.scene).name} at dp = {args.dp:g}, the live window at {args.fps:g} frames/s, {args.rounds} "
          f"rounds of {args.frames} frames from t = 0.5 s, medians over the rounds:")
    for (scheme, mode), f in figures.items():
        print(f"  {scheme}, {mode}: readout sim/wall {statistics.median(f['readout']):.4f}, the window's pace with "
              f"its drawing {statistics.median(f['pace']):.4f} simulated s per wall s at "
              f"{statistics.median(f['fps']):.1f} frames/s; a frame's drawing {statistics.median(f['draw_ms']):.0f} ms "
              f"(widgets, drawing and show(); show() alone {statistics.median(f['show_ms']):.0f} ms)  "
              f"(paces: {', '.join(f'{v:.3f}' for v in f['pace'])})")
    for mode in modes:
        dfsph, wcsph = figures["dfsph", mode], figures["wcsph", mode]
        print(f"  {mode}: ratio of the readouts {statistics.median(dfsph['readout']) / statistics.median(wcsph['readout']):.2f}x, "
              f"of the paces {statistics.median(dfsph['pace']) / statistics.median(wcsph['pace']):.2f}x")
    if args.turns:
        for scheme in controllers:
            paces = [a / b for a, b in zip(figures[scheme, "overlapped"]["pace"], figures[scheme, "turns"]["pace"])]
            print(f"  {scheme}: overlapped over taking turns, the pace {statistics.median(paces):.2f}x (median of "
                  f"the rounds: {', '.join(f'{v:.2f}' for v in paces)})")


if __name__ == "__main__":
    sys.exit(main())

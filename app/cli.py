"""The ``ngpca-studio`` command line.

``ngpca-studio`` alone starts the browser app on the square sample. Subcommands:

- ``train DEMO.csv [DEMO.csv ...] -o MODEL.npz``: learn one or several demonstrations
  into one model (progress on the terminal);
- ``reproduce MODEL.npz --steps N --start X,Y,Z [--reverse] [--offset DX,DY,DZ] -o OUT.csv``:
  play it back, optionally moved by the offset ``P_d`` (eq. 13);
- ``experiment ddr|noise|kinematics``: the paper's experiments (Table 2, Fig. 7, kinematics);
- ``serve``: the browser app with options.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from app.experiments.progress import stderr_progress
from app.resources import SAMPLES, sample_path
from ngpca import NGPCA
from ngpca.io import load_demo, save_demo
from ngpca.preprocess import Preprocessing
from ngpca.sequence import (
    SAMPLE_PERIOD,
    SEQUENCE_DEFAULTS,
    SequenceSettings,
    fit_demonstrations,
    rollout,
)


def _point(text: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in metres; got {text!r}") from None
    if values.shape != (3,) or not np.isfinite(values).all():
        raise argparse.ArgumentTypeError(f"expected three finite numbers X,Y,Z; got {text!r}")
    return values


#: Options whose value is a point: ``--offset -0.1,0,0`` is joined to ``--offset=-0.1,0,0``
#: before parsing, since argparse takes a value starting with "-" for an option.
POINT_OPTIONS = ("--start", "--offset")


def _join_point_values(argv: list[str]) -> list[str]:
    joined, i = [], 0
    while i < len(argv):
        if argv[i] in POINT_OPTIONS and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            joined.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            joined.append(argv[i])
            i += 1
    return joined


def _demo_path(text: str) -> Path:
    """A demonstration CSV path, or the name of a shipped sample (``square``, ...)."""
    path = Path(text)
    if not path.exists() and text in SAMPLES:
        return sample_path(text)
    return path


def cmd_train(args) -> int:
    demos = [load_demo(path)[1] for path in args.demos]
    preprocessing = None if args.raw else Preprocessing(smoothing=args.smoothing,
                                                         spacing=args.spacing)
    settings = SequenceSettings(preprocessing=preprocessing, window=args.window,
                                sigma_floor=args.sigma_floor)
    total = args.epochs if args.solver == "batch" else args.iterations
    params = dict(n_units=args.units, n_components=args.components, n_iter=args.iterations,
                  n_epochs=args.epochs, seed=args.seed, solver=args.solver,
                  callback_every=max(args.iterations // 50, 1))
    progress = stderr_progress("training")
    model = fit_demonstrations(demos, settings, callback=lambda step, _: progress(step, total),
                               names=[path.name for path in args.demos], **params)
    model.save(args.output)
    print(f"saved {args.output}: {model.n_units} units, d={model.n_features_in_}, "
          f"q={model.n_components}, {model.n_iter_} steps")
    return 0


def cmd_reproduce(args) -> int:
    model = NGPCA.load(args.model)
    result = rollout(model, args.start, args.steps, reverse=args.reverse, noise=args.noise,
                     rng=args.seed, offset=args.offset)
    t = np.arange(len(result.positions)) * SAMPLE_PERIOD
    save_demo(args.output, t, result.positions)
    print(f"wrote {args.output}: {len(t)} points")
    return 0


def cmd_experiment(args) -> int:
    from app.experiments.sweeps import run_experiment

    for path in run_experiment(args.name, args.demo, args.seed, args.out, args.quick):
        print(f"wrote {path}")
    return 0


def cmd_serve(args) -> int:
    from app.studio.server import serve

    serve(host=args.host, port=args.port, data_dir=args.data_dir, demo=args.demo)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ngpca-studio",
        description="Teach a simulated arm a motion and see what NGPCA learned. "
                    "Without a command: start the browser app on the square sample.")
    sub = parser.add_subparsers(dest="command")

    train = sub.add_parser("train", help="learn one or several demonstration CSVs (t,x,y,z) "
                                         "into one model")
    train.add_argument("demos", type=_demo_path, nargs="+", metavar="DEMO",
                       help=f"a CSV file, or a shipped sample: {', '.join(SAMPLES)}")
    train.add_argument("-o", "--output", type=Path, required=True, help="model file (.npz)")
    train.add_argument("--units", type=int, default=SEQUENCE_DEFAULTS["n_units"])
    train.add_argument("--components", type=int, default=SEQUENCE_DEFAULTS["n_components"])
    train.add_argument("--iterations", type=int, default=SEQUENCE_DEFAULTS["n_iter"])
    train.add_argument("--solver", choices=["online", "batch"], default="online")
    train.add_argument("--epochs", type=int, default=30, help="passes of the batch solver")
    train.add_argument("--window", type=int, default=SequenceSettings.window,
                       help="points per pattern (2: the paper's pairs)")
    train.add_argument("--sigma-floor", type=float, default=SequenceSettings.sigma_floor,
                       help="floor on the units' minor std, in resampled spacings")
    train.add_argument("--smoothing", type=float, default=Preprocessing.smoothing,
                       help="Gaussian smoothing along time, samples")
    train.add_argument("--spacing", type=float, default=None,
                       help="resampling spacing along the path, metres (default: extent/30)")
    train.add_argument("--raw", action="store_true",
                       help="no smoothing or resampling (the paper's raw pairs)")
    train.add_argument("--seed", type=int, default=0)
    train.set_defaults(func=cmd_train)

    reproduce = sub.add_parser("reproduce", help="play a trained model back into a CSV")
    reproduce.add_argument("model", type=Path)
    reproduce.add_argument("--steps", type=int, required=True)
    reproduce.add_argument("--start", type=_point, required=True, help="X,Y,Z in metres")
    reproduce.add_argument("--reverse", action="store_true")
    reproduce.add_argument("--offset", type=_point, default=None, metavar="DX,DY,DZ",
                           help="play the motion moved by this translation, metres (P_d, "
                                "eq. 13); the start is in the moved frame")
    reproduce.add_argument("--noise", type=float, default=0.0, help="feedback noise e (eq. 18)")
    reproduce.add_argument("--seed", type=int, default=0)
    reproduce.add_argument("-o", "--output", type=Path, required=True)
    reproduce.set_defaults(func=cmd_reproduce)

    experiment = sub.add_parser("experiment", help="the paper's experiments")
    experiment.add_argument("name", choices=["ddr", "noise", "kinematics"])
    experiment.add_argument("--demo", type=_demo_path, default=None,
                            help="demonstration CSV or sample name (default: square)")
    experiment.add_argument("--seed", type=int, default=0)
    experiment.add_argument("--out", type=Path, default=Path("results"))
    experiment.add_argument("--quick", action="store_true", help="a small, fast setting")
    experiment.set_defaults(func=cmd_experiment)

    serve = sub.add_parser("serve", help="the browser app (the default command)")
    _add_serve_options(serve)
    serve.set_defaults(func=cmd_serve)
    _add_serve_options(parser)
    return parser


def _add_serve_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=8080)
    parser.add_argument("--data-dir", type=Path, default=None,
                        help="where recordings and models are kept "
                             "(default $XDG_DATA_HOME/ngpca-studio or ~/.local/share/ngpca-studio)")
    parser.add_argument("--demo", type=Path, default=None,
                        help="demonstration CSV to open (default: the last session or the "
                             "square sample)")


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(_join_point_values(sys.argv[1:] if argv is None else argv))
    func = getattr(args, "func", cmd_serve)
    try:
        return func(args)
    except ValueError as exc:
        print(f"ngpca-studio: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())

"""The ``ngpca-studio`` command line.

``ngpca-studio`` alone starts the browser app on the square sample. Subcommands:

- ``train DEMO.csv -o MODEL.npz``: learn a demonstration (progress on the terminal);
- ``reproduce MODEL.npz --steps N --start X,Y,Z [--reverse] -o OUT.csv``: play it back;
- ``experiment ddr|noise|kinematics``: the paper's experiments (Table 2, Fig. 7, kinematics);
- ``serve``: the browser app with options.

``serve`` and ``experiment`` take ``--urdf PATH`` (another robot than the MiniARM) with
``--ee-link NAME``, ``--home q1,...,qn`` and ``--package-path DIR`` (:mod:`app.arm_spec`).
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import numpy as np

from app.arm_spec import add_arm_options, arm_spec, normalise_vector_options
from app.progress import stderr_progress
from ngpca.io import load_demo, load_model, save_demo, save_model
from ngpca.preprocess import Preprocessing
from ngpca.sequence import SEQUENCE_DEFAULTS, SequenceSettings, fit_sequence, rollout

STATIC = Path(__file__).resolve().parents[1] / "static"
DEFAULT_DEMO = STATIC / "square.csv"
DT = 0.08  # the paper's sampling period, seconds


def _point(text: str) -> np.ndarray:
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in metres; got {text!r}") from None
    if values.shape != (3,) or not np.isfinite(values).all():
        raise argparse.ArgumentTypeError(f"expected three finite numbers X,Y,Z; got {text!r}")
    return values


def cmd_train(args) -> int:
    _, X = load_demo(args.demo)
    preprocessing = None if args.raw else Preprocessing(smoothing=args.smoothing,
                                                         spacing=args.spacing)
    settings = SequenceSettings(preprocessing=preprocessing, window=args.window,
                                sigma_floor=args.sigma_floor)
    total = args.epochs if args.solver == "batch" else args.iterations
    params = dict(n_units=args.units, n_components=args.components, n_iter=args.iterations,
                  n_epochs=args.epochs, seed=args.seed, solver=args.solver,
                  callback_every=max(args.iterations // 50, 1))
    progress = stderr_progress("training")
    model = fit_sequence(X, settings, callback=lambda step, _: progress(step, total), **params)
    model.metadata_["demonstration"] = str(args.demo)
    save_model(model, args.output)
    print(f"saved {args.output}: {model.n_units} units, d={model.n_features_in_}, "
          f"q={model.n_components}, {model.n_iter_} steps")
    return 0


def cmd_reproduce(args) -> int:
    model = load_model(args.model)
    result = rollout(model, args.start, args.steps, reverse=args.reverse, noise=args.noise,
                     rng=args.seed)
    t = np.arange(len(result.positions)) * DT
    save_demo(args.output, t, result.positions)
    print(f"wrote {args.output}: {len(t)} points")
    return 0


def cmd_experiment(args) -> int:
    from .experiments import run_experiment

    for path in run_experiment(args.name, args.demo, args.seed, args.out, args.quick,
                               arm=arm_spec(args)):
        print(f"wrote {path}")
    return 0


def cmd_serve(args) -> int:
    from .server import serve

    serve(host=args.host, port=args.port, data_dir=args.data_dir, demo=args.demo,
          arm=arm_spec(args))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ngpca-studio",
        description="Teach a simulated arm a motion and see what NGPCA learned. "
                    "Without a command: start the browser app on the square sample.")
    sub = parser.add_subparsers(dest="command")

    train = sub.add_parser("train", help="learn a demonstration CSV (t,x,y,z)")
    train.add_argument("demo", type=Path)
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
    reproduce.add_argument("--noise", type=float, default=0.0, help="feedback noise e (eq. 18)")
    reproduce.add_argument("--seed", type=int, default=0)
    reproduce.add_argument("-o", "--output", type=Path, required=True)
    reproduce.set_defaults(func=cmd_reproduce)

    experiment = sub.add_parser("experiment", help="the paper's experiments")
    experiment.add_argument("name", choices=["ddr", "noise", "kinematics"])
    experiment.add_argument("--demo", type=Path, default=DEFAULT_DEMO)
    experiment.add_argument("--seed", type=int, default=0)
    experiment.add_argument("--out", type=Path, default=Path("results"))
    experiment.add_argument("--quick", action="store_true", help="a small, fast setting")
    add_arm_options(experiment)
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
    add_arm_options(parser)


def _log_to_stderr() -> None:
    """Show the app's own log (the end effector chosen, meshes replaced) on stderr."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
    log = logging.getLogger("app")
    if not log.handlers:
        log.addHandler(handler)
        log.setLevel(logging.INFO)


def main(argv: list[str] | None = None) -> int:
    _log_to_stderr()
    parser = build_parser()
    args = parser.parse_args(normalise_vector_options(sys.argv[1:] if argv is None else argv))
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

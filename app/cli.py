"""The ``ngpca-studio`` command line.

``ngpca-studio`` alone starts the browser app on the square sample. Subcommands:

- ``train DEMO.csv [DEMO.csv ...] -o MODEL.npz``: learn one or several demonstrations
  into one model (progress on the terminal);
- ``reproduce MODEL.npz --steps N --start X,Y,Z [--reverse] -o OUT.csv``: play it back;
- ``experiment ddr|noise|kinematics``: the paper's experiments (Table 2, Fig. 7, kinematics);
- ``serve``: the browser app with options.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

from app.experiments.progress import stderr_progress
from app.resources import SAMPLES, sample_path
from ngpca import NGPCA
from ngpca.io import check_output, load_demo, save_demo
from ngpca.preprocess import Preprocessing
from ngpca.sequence import (
    SAMPLE_PERIOD,
    SEQUENCE_DEFAULTS,
    SequenceSettings,
    fit_demonstrations,
    rollout,
    sequence_point_dim,
)

#: Options whose value is a comma-separated vector, which may start with a minus sign.
VECTOR_OPTIONS = ("--start",)


def _join_vector_values(argv: list[str]) -> list[str]:
    """``--start -0.05,0,0.2`` as ``--start=-0.05,0,0.2``: argparse would otherwise read a
    value starting with ``-`` as an option (half of every workspace is negative)."""
    out, i = [], 0
    while i < len(argv):
        if argv[i] == "--":
            return out + argv[i:]
        if _is_vector_option(argv[i]) and i + 1 < len(argv) and argv[i + 1].startswith("-"):
            out.append(f"{argv[i]}={argv[i + 1]}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def _is_vector_option(arg: str) -> bool:
    """``--start`` or an abbreviation argparse accepts for it (``--sta``)."""
    return len(arg) >= 4 and any(option.startswith(arg) for option in VECTOR_OPTIONS)


def _point(text: str) -> np.ndarray:
    """X,Y,Z as people type it: commas and/or spaces, optional brackets, a Unicode minus."""
    cleaned = text.replace("\u2212", "-").strip().strip("()[]")
    try:
        values = np.array([float(v) for v in re.split(r"[,;\s]+", cleaned.strip()) if v])
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in metres; got {text!r}") from None
    if values.shape != (3,) or not np.isfinite(values).all():
        raise argparse.ArgumentTypeError(f"expected three finite numbers X,Y,Z; got {text!r}")
    return values


def _demo_path(text: str) -> Path:
    """A demonstration CSV path, or the name of a shipped sample (``square``, ...)."""
    path = Path(text)
    if not path.exists() and text in SAMPLES:
        return sample_path(text)
    return path


def cmd_train(args) -> int:
    check_output(args.output, inputs=args.demos)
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
    check_output(args.output, inputs=[args.model])
    model = NGPCA.load(args.model)
    sequence_point_dim(model, str(args.model))
    result = rollout(model, args.start, args.steps, reverse=args.reverse, noise=args.noise,
                     rng=args.seed)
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
    args = parser.parse_args(_join_vector_values(sys.argv[1:] if argv is None else list(argv)))
    func = getattr(args, "func", cmd_serve)
    try:
        return func(args)
    except ValueError as exc:
        print(f"ngpca-studio: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # a file system failure no check foresaw (e.g. a disk removed)
        print(f"ngpca-studio: error: {exc.filename or 'a file'}: {exc.strerror or exc}",
              file=sys.stderr)
        return 2
    except MemoryError:
        print("ngpca-studio: error: out of memory; see the README's Limits for the sizes "
              "this program is made for", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())

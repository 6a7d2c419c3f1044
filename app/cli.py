"""The ``ngpca-studio`` command line.

``ngpca-studio`` alone starts the browser app on the square sample. Subcommands:

- ``train DEMO.csv [DEMO.csv ...] -o MODEL.npz [--separate | --group 1-4 ...]``: learn one
  or several demonstrations into one model of motions: demonstrations of one motion (they
  run together the same way to a common goal) become one skill, the others paths, unless
  ``--separate`` (every file its own path) or ``--group`` (files by position) says
  otherwise (progress on the terminal, a short report, ``--verbose`` for its detail);
- ``reproduce MODEL.npz --start X,Y,Z [--motion NAME|K] [--steps N] [--reverse]
  [--offset DX,DY,DZ] [--through-arm] -o OUT.csv``: play one motion back in real time (by
  default the one that best explains the start; a skill flows to its goal), optionally
  moved by the offset ``P_d`` (eq. 13), through the arm with the joint trajectory; with
  ``--through-arm`` and ``-o run.mcap``, ``run.db3`` or a folder, as a ROS 2 bag
  (:mod:`app.arm.ros_bag`);
- ``export MODEL.npz -o model.h [--float32]``: the model as a C99 header (microcontrollers);
- ``experiment ddr|noise|kinematics``: the paper's experiments (Table 2, Fig. 7, kinematics);
- ``serve``: the browser app with options. It prints the address to open, with an access
  token (``?token=...``): only a browser that opened it may drive the studio, and only from
  the studio's own origin (:mod:`app.studio.security`). ``--host`` may then name a network
  address; ``--no-token`` turns the token off, for loopback only.

``reproduce`` and ``experiment`` take ``--paper-completion``: the paper's completion
everywhere, far from the path too (by default a far start comes straight back,
:class:`ngpca.sequence.Reproducer`'s ``support``).

``serve``, ``experiment`` and ``reproduce --through-arm`` take ``--urdf PATH`` (another robot
than the MiniARM) with ``--ee-link NAME``, ``--home q1,...,qn`` and ``--package-path DIR``
(:class:`app.arm.spec.ArmSpec`).
"""

from __future__ import annotations

import argparse
import logging
import re
import sys
from pathlib import Path

import numpy as np

from app.arm.joint_trajectory import reproduce_through_arm, save_joint_trajectory
from app.arm.mesh_paths import robot_files
from app.arm.spec import ArmSpec
from app.experiments.progress import slow_start_notice, stderr_progress
from app.resources import SAMPLES, sample_path
from ngpca import NGPCA
from ngpca.export_c import write_header
from ngpca.files import check_output, output_target
from ngpca.io import load_demo, save_demo
from ngpca.messages import short_numbers
from ngpca.preprocess import Preprocessing
from ngpca.sequence import (
    ANY_MOTION,
    SEQUENCE_DEFAULTS,
    SUPPORT,
    Reproducer,
    SequenceModel,
    SequenceSettings,
    carried_paths,
    fit_motions,
    rollout,
    sequence_point_dim,
)

#: Options whose value is a comma-separated vector, which may start with a minus sign.
VECTOR_OPTIONS = ("--start", "--home", "--offset")


def join_vector_values(argv: list[str]) -> list[str]:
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
    """X,Y,Z in metres, typed as :func:`_vector` reads it."""
    try:
        values = np.array(_vector(text))
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z in metres; got {text!r}") from None
    if values.shape != (3,):
        raise argparse.ArgumentTypeError(f"expected three finite numbers X,Y,Z; got {text!r}")
    return values


def _demo_path(text: str) -> Path:
    """A demonstration CSV path, or the name of a shipped sample (``square``, ...)."""
    path = Path(text)
    if not path.exists() and text in SAMPLES:
        return sample_path(text)
    return path


def parse_groups(specs: list[str], count: int) -> list[list[int]]:
    """``--group`` values (``1-4``, ``5,6``, ``1-3,7``: demonstrations by their place on the
    command line, 1 for the first) as lists of indices (0 for the first).

    Raises
    ------
    ValueError
        If a value is not such a list, names a place beyond ``count``, puts one
        demonstration alone in a skill, or a demonstration in two groups.
    """
    groups, seen = [], set()
    for spec in specs:
        members = []
        for part in spec.replace(" ", "").split(","):
            match = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
            if not match:
                raise ValueError(f"--group {spec!r}: expected demonstrations by place, e.g. "
                                 f"1-4 or 5,6")
            first, last = int(match[1]), int(match[2] or match[1])
            if not 1 <= first <= last <= count:
                raise ValueError(f"--group {spec!r}: places run from 1 to {count} (the "
                                 f"demonstrations given)")
            members += range(first - 1, last)
        if len(set(members)) < 2:
            raise ValueError(f"--group {spec!r} puts one demonstration in a skill; a skill "
                             f"needs at least 2 (leave it out of --group to train it as a "
                             f"path)")
        if seen & set(members):
            raise ValueError(f"--group {spec!r}: demonstration {min(seen & set(members)) + 1} "
                             f"is already in another group")
        seen |= set(members)
        groups.append(sorted(set(members)))
    return groups


def cmd_train(args) -> int:
    """``ngpca-studio train``: learn the demonstrations into one model, verify it, save it;
    exit 1 if it is unverified (unless ``--allow-unverified``)."""
    check_output(args.output, inputs=args.demos)
    loaded = [load_demo(path) for path in args.demos]
    preprocessing = None if args.raw else Preprocessing(smoothing=args.smoothing,
                                                         spacing=args.spacing)
    settings = SequenceSettings(preprocessing=preprocessing, window=args.window,
                                sigma_floor=args.sigma_floor)
    params = dict(n_components=args.components, n_epochs=args.epochs, seed=args.seed,
                  solver=args.solver)
    params.update({name: value for name, value in
                   (("n_units", args.units), ("n_iter", args.iterations)) if value is not None})
    groups = None
    if args.separate:
        groups = [[k] for k in range(len(loaded))]
    elif args.group:
        groups = parse_groups(args.group, len(loaded))
    progress = stderr_progress("training")

    def retrying(rung: str, why: str) -> None:
        print(f"retrying with {rung}: {why}", file=sys.stderr)

    with slow_start_notice("starting: the first training after installing compiles its "
                           "kernels (about a minute, once)") as started:

        def report(step: int, model: NGPCA) -> None:
            started()
            progress(step, model.n_epochs if model.solver == "batch" else model.n_iter)

        model = fit_motions([X for _, X in loaded], [t for t, _ in loaded],
                            [path.name for path in args.demos], groups, settings,
                            callback=report, on_retry=retrying, **params)
    model.save(args.output)
    verification = model.report
    kinds = [m.kind for m in model.motions]
    counted = ", ".join(f"{kinds.count(kind)} {kind}{'s' if kinds.count(kind) > 1 else ''}"
                        for kind in ("skill", "path") if kind in kinds)
    print(f"saved {args.output}: {len(model.motions)} motion"
          f"{'s' if len(model.motions) > 1 else ''} ({counted}), "
          f"{model.estimator.n_units} units")
    print("\n".join(verification.lines(verbose=args.verbose)))
    if not verification.passed and not args.allow_unverified:
        print("ngpca-studio: the model is saved but unverified (pass --allow-unverified to "
              "accept it; --verbose for the detail)", file=sys.stderr)
        return 1
    return 0


def motion_option(text: str | None) -> int | str | None:
    """``--motion``: a motion's number (1 for the first), its name, or ``any``."""
    if text is None or text == ANY_MOTION:
        return text
    return int(text) - 1 if text.isdigit() else text


def motion_of_path(model: SequenceModel, demonstration: str) -> int | None:
    """The place of the motion holding learned path ``demonstration`` (a number from 1 or
    a name, as ``--from`` takes it); None if the model does not say."""
    names = list(model.metadata.demonstrations)
    index = (names.index(demonstration) if demonstration in names
             else int(demonstration) - 1 if demonstration.isdigit() else -1)
    counts = np.cumsum([len(m.paths) for m in model.motions])
    if not model.owns_units or not 0 <= index < (counts[-1] if len(counts) else 0):
        return None
    return int(np.searchsorted(counts, index, side="right"))


def cmd_reproduce(args) -> int:
    """``ngpca-studio reproduce``: play a model from a start (or through the arm) and write
    the positions, with real times, as CSV."""
    robot = robot_files(args.urdf, args.package_path) if args.through_arm else []
    bag = args.through_arm and args.output.suffix.lower() != ".csv"  # any other: a ROS bag
    if bag:
        from app.arm import ros_bag  # rosbags only when a bag is written

        if not args.output.suffix:  # a bag folder (no input is one): say if it exists
            ros_bag.check_bag_output(args.output)
    check_output(args.output, inputs=[args.model, *robot])  # before the suffix's storage
    if bag:
        storage = ros_bag.check_bag_output(args.output)
    elif args.output.suffix.lower() in (".mcap", ".db3"):
        raise ValueError(f"{args.output}: a ROS 2 bag holds joint values; add --through-arm")
    model = SequenceModel.load(args.model)
    sequence_point_dim(model, str(args.model))
    motion = motion_option(args.motion)
    if args.start_on is not None:
        args.start = model.start_on(args.start_on, args.reverse) + (
            0.0 if args.offset is None else args.offset)
        if motion is None:  # the motion that learned this demonstration
            motion = motion_of_path(model, args.start_on)
    played = Reproducer(model, args.start, args.reverse, offset=args.offset,
                        support=support(args), motion=motion)
    steps = args.steps
    if steps is None:
        if played.skill is None:
            raise ValueError("--steps is needed to play a path (a skill plays until it rests "
                             "at its goal)")
        steps = played.skill.run_steps
    if played.motion is not None:
        record = model.motions[played.motion]
        print(f"playing motion {played.motion + 1} ({record.name or 'unnamed'}, {record.kind})")
    if args.through_arm:
        arm = arm_spec(args).load()
        if bag:
            ros_bag.check_ros_names(arm)
        t, X, Q = reproduce_through_arm(model, arm, args.start, steps, args.reverse,
                                        args.noise, args.seed, support=support(args),
                                        motion=motion, offset=args.offset)
        if bag:
            ros_bag.save_bag(args.output, ros_bag.ArmRun(
                t, Q, arm, model, carried_paths(model), args.noise, args.start, args.reverse,
                args.seed))
            print(f"wrote {args.output}: a ROS 2 bag ({storage.name.lower()}), {len(t)} "
                  f"points, {t[-1]:.1f} s, joints {', '.join(arm.joint_names)}")
            return 0
        save_joint_trajectory(args.output, t, X, Q, arm.joint_names)
        print(f"wrote {args.output}: {len(t)} points, joints {', '.join(arm.joint_names)}")
        return 0
    result = rollout(model, args.start, steps, reverse=args.reverse, noise=args.noise,
                     rng=args.seed, offset=args.offset, support=support(args), motion=motion)
    save_demo(args.output, result.times, result.positions)
    ending = ""
    if played.skill is not None and not args.reverse:
        goal = played.skill.goal + (0.0 if args.offset is None else args.offset)
        ending = f", ends {np.linalg.norm(result.positions[-1] - goal) * 1e3:.2f} mm from its goal"
    print(f"wrote {args.output}: {len(result.times)} points, {result.times[-1]:.1f} s{ending}")
    return 0


def cmd_export(args) -> int:
    """``ngpca-studio export``: the model as a C99 header."""
    if output_target(args.output).parent.is_dir():  # else the write creates it: no input there
        check_output(args.output, inputs=[args.model])
    write_header(SequenceModel.load(args.model), args.output, float32=args.float32)
    print(f"wrote {args.output}")
    return 0


def support(args) -> float | None:
    """The reproduction's support: the default, or None with ``--paper-completion``."""
    return None if args.paper_completion else SUPPORT


def add_completion_option(parser: argparse.ArgumentParser) -> None:
    """``--paper-completion``: the paper's completion everywhere, far from the path too."""
    parser.add_argument("--paper-completion", action="store_true",
                        help="complete every step as the paper does (eq. 15), far from the "
                             "path too; by default a point beyond a unit's 99.9 %% region is "
                             "completed from the region's edge, so far starts come straight "
                             "back")


def cmd_experiment(args) -> int:
    """``ngpca-studio experiment``: one of the paper's sweeps, its CSV and plot written."""
    from app.experiments.registry import run_experiment

    if args.out.is_dir():  # else run_experiment creates it (and nothing in it is an input)
        inputs = [path for path in (args.demo,) if path is not None]
        inputs += robot_files(args.urdf, args.package_path)
        for written in (args.out / f"{args.name}.csv", args.out / f"{args.name}.png"):
            check_output(written, inputs=inputs)
    for path in run_experiment(args.name, args.demo, args.seed, args.out, args.quick,
                               arm=arm_spec(args), support=support(args)):
        print(f"wrote {path}")
    return 0


def cmd_serve(args) -> int:
    """``ngpca-studio serve`` (and no command at all): the browser studio."""
    from app.studio.server import serve

    serve(host=args.host, port=args.port, data_dir=args.data_dir, demo=args.demo,
          arm=arm_spec(args), token="" if args.no_token else None)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``ngpca-studio`` argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="ngpca-studio",
        description="Teach a simulated arm a motion and see what NGPCA learned. "
                    "Without a command: start the browser app on the square sample.")
    sub = parser.add_subparsers(dest="command")

    train = sub.add_parser("train", help="learn one or several demonstration CSVs (t,x,y,z) "
                                         "into one model")
    train.add_argument("demos", type=_demo_path, nargs="+", metavar="DEMO",
                       help=f"a CSV file, or a shipped sample: {', '.join(SAMPLES)}")
    grouping = train.add_mutually_exclusive_group()
    grouping.add_argument("--separate", action="store_true",
                          help="train every demonstration as a path of its own (by default "
                               "demonstrations that run together the same way to a common "
                               "goal are one skill)")
    grouping.add_argument("--group", action="append", default=[], metavar="PLACES",
                          help="these demonstrations, by their place on the command line, are "
                               "one skill: 1-4, 5,6 or 1-3,7 (repeatable; the others are paths "
                               "of their own)")
    train.add_argument("--verbose", action="store_true",
                       help="the verification's detail: every check of every motion")
    train.add_argument("-o", "--output", type=Path, required=True, help="model file (.npz)")
    train.add_argument("--units", type=int, default=None,
                       help="default: one per 4 resampled points of the distinct path, at "
                            f"least {SEQUENCE_DEFAULTS['n_units']}")
    train.add_argument("--components", type=int, default=SEQUENCE_DEFAULTS["n_components"])
    train.add_argument("--iterations", type=int, default=None,
                       help=f"online steps; default {SEQUENCE_DEFAULTS['n_iter']:,} per "
                            f"{SEQUENCE_DEFAULTS['n_units']} units")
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
    train.add_argument("--allow-unverified", action="store_true",
                       help="exit 0 even when the model fails its verification")
    train.set_defaults(func=cmd_train)

    reproduce = sub.add_parser("reproduce", help="play a trained model back into a CSV")
    reproduce.add_argument("model", type=Path)
    reproduce.add_argument("--steps", type=int, default=None,
                           help="steps to play (default for a skill: until it rests at its "
                                "goal; needed for a path)")
    reproduce.add_argument("--motion", default=None, metavar="NAME|K",
                           help="the motion to play, by name or number (1: the first); "
                                "default the one that best explains the start; 'any': the "
                                "paper's recall over all units")
    start = reproduce.add_mutually_exclusive_group(required=True)
    start.add_argument("--start", type=_point, help="X,Y,Z in metres")
    start.add_argument("--from", dest="start_on", metavar="DEMO",
                       help="start on a demonstration the model learned, by number (1: the "
                            "first) or name: its first point, its last with --reverse")
    reproduce.add_argument("--reverse", action="store_true")
    reproduce.add_argument("--offset", type=_point, default=None, metavar="DX,DY,DZ",
                           help="play the motion moved by this translation, metres (P_d, "
                                "eq. 13); the start is in the moved frame")
    reproduce.add_argument("--noise", type=float, default=0.0, help="feedback noise e (eq. 18)")
    reproduce.add_argument("--through-arm", action="store_true",
                           help="play through the arm (IK, joint limits, eq. 18 on the joints) "
                                "and add one column per joint, radians")
    reproduce.add_argument("--seed", type=int, default=0)
    add_completion_option(reproduce)
    reproduce.add_argument("-o", "--output", type=Path, required=True,
                           help="CSV; with --through-arm also a ROS 2 bag: .mcap (MCAP), "
                                ".db3 (sqlite3) or a folder (no suffix, sqlite3)")
    add_arm_options(reproduce)
    reproduce.set_defaults(func=cmd_reproduce)

    export = sub.add_parser("export", help="write a sequence model as a C99 header")
    export.add_argument("model", type=Path)
    export.add_argument("-o", "--output", type=Path, required=True, help="header file (.h)")
    export.add_argument("--float32", action="store_true",
                        help="single precision (float) instead of double")
    export.set_defaults(func=cmd_export)

    experiment = sub.add_parser("experiment", help="the paper's experiments")
    experiment.add_argument("name", choices=["ddr", "noise", "kinematics"])
    experiment.add_argument("--demo", type=_demo_path, default=None,
                            help="demonstration CSV or sample name (default: square)")
    experiment.add_argument("--seed", type=int, default=0)
    experiment.add_argument("--out", type=Path, default=Path("results"))
    experiment.add_argument("--quick", action="store_true", help="a small, fast setting")
    add_completion_option(experiment)
    add_arm_options(experiment)
    experiment.set_defaults(func=cmd_experiment)

    serve = sub.add_parser("serve", help="the browser app (the default command)")
    _add_serve_options(serve)
    serve.set_defaults(func=cmd_serve)
    _add_serve_options(parser)
    return parser


def _add_serve_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--host", default="127.0.0.1",
                        help="address to listen on (default 127.0.0.1; a network address "
                             "needs the access token, which is on unless --no-token)")
    parser.add_argument("--no-token", action="store_true",
                        help="no access token in the address (loopback --host only; the "
                             "Origin and Host checks stay)")
    parser.add_argument("--port", type=int, default=8080)
    parser.add_argument("--data-dir", type=Path, default=None,
                        help="where recordings and models are kept "
                             "(default $XDG_DATA_HOME/ngpca-studio or ~/.local/share/ngpca-studio)")
    parser.add_argument("--demo", type=Path, default=None,
                        help="demonstration CSV to open (default: the last session or the "
                             "square sample)")
    add_arm_options(parser)


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever ``sys.stderr`` is when a record is emitted (not when created)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value) -> None:  # StreamHandler.__init__ sets it; always sys.stderr
        pass


def _log_to_stderr() -> None:
    """Show the app's own log (the end effector chosen, meshes replaced) on stderr."""
    handler = _StderrHandler()
    handler.setFormatter(logging.Formatter("%(levelname)s: %(message)s"))
    log = logging.getLogger("app")
    if not log.handlers:
        log.addHandler(handler)
        log.setLevel(logging.INFO)


def _vector(text: str) -> tuple[float, ...]:
    """Q1,...,QN as people type it: commas and/or spaces, optional brackets, a Unicode
    minus."""
    cleaned = text.replace("\u2212", "-").strip().strip("()[]")
    try:
        values = tuple(float(v) for v in re.split(r"[,;\s]+", cleaned.strip()) if v)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers; got "
                                         f"{text!r}") from None
    if not values or not np.isfinite(values).all():
        raise argparse.ArgumentTypeError(f"expected finite numbers; got {text!r}")
    return values


def add_arm_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--urdf``, ``--ee-link``, ``--home`` and ``--package-path`` to ``parser``."""
    group = parser.add_argument_group("robot")
    group.add_argument("--urdf", type=Path, default=None,
                       help="the robot's URDF (default: the MiniARM)")
    group.add_argument("--ee-link", default=None,
                       help="end-effector link (default: the tip of the longest actuated "
                            "chain, named in the log)")
    group.add_argument("--home", type=_vector, default=None, metavar="Q1,...,QN",
                       help="home posture, radians (metres for prismatic joints); default the "
                            "middle of each joint's range")
    group.add_argument("--package-path", type=Path, action="append", default=[],
                       metavar="DIR", help="folder searched for package:// meshes "
                                           "(repeatable; ROS_PACKAGE_PATH is searched too)")


def arm_spec(args: argparse.Namespace) -> ArmSpec:
    """The :class:`ArmSpec` of parsed options from :func:`add_arm_options`."""
    return ArmSpec(urdf=args.urdf, ee_link=args.ee_link, home=args.home,
                   package_paths=tuple(args.package_path))


def main(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``); returns the exit status
    (2 with one line on stderr for bad input)."""
    _log_to_stderr()
    parser = build_parser()
    args = parser.parse_args(join_vector_values(sys.argv[1:] if argv is None else list(argv)))
    func = getattr(args, "func", cmd_serve)
    try:
        return func(args)
    except ValueError as exc:
        print(f"ngpca-studio: error: {short_numbers(str(exc))}", file=sys.stderr)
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

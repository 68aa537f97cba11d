# Copyright 2026 gear_hil maintainers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""What the verbs of ``gear-hil`` share: option groups, the run configuration, the summary.

Bad input exits with code :data:`EXIT_BAD_INPUT` and one line on stderr that names the
problem; :func:`flag_message` names the flag of a configuration field.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import time

from gear_control import ControllerParams
from gear_control.laws import gear_sections, law_summary, LawSetup, load_law
from gear_control.pid import PidLaw
from gear_hil.analysis.rows import ROWS
from gear_hil.bag.rosbag2 import is_bag_folder
from gear_hil.base.errors import CommandLineError, ParameterError
from gear_hil.base.params import from_mapping, load_sections
from gear_hil.sim.simulate import SimConfig, SimResult

EXIT_BAD_INPUT = 2

#: The ROS 2 modules of ``pip install 'gear_hil[ros]'`` (rclpy and the message packages):
#: a verb that needs one where it is missing exits with one line (gear_hil.cli.main).
ROS_MODULES = frozenset({'builtin_interfaces', 'diagnostic_msgs', 'geometry_msgs',
                         'lifecycle_msgs', 'rcl_interfaces', 'rclpy', 'rosgraph_msgs',
                         'rosidl_runtime_py', 'rpyutils', 'sensor_msgs', 'std_msgs'})

#: Config field -> the command-line flag that sets it, for error messages.
FLAGS = {
    'runway.grade': '--grade', 'runway.speed_m_per_s': '--speed', 'duration_s': '--duration',
    'dt_s': '--dt', 'runway.seed': '--seed', 'mode': '--mode', 'runway.tracks': '--tracks',
    'runway.coherence': '--coherence', 'runway.sigma_m': '--sigma',
    'runway.alpha_rad_per_m': '--alpha', 'settle_s': '--settle',
    'controller_timeout_s': '--controller-timeout', 'on_controller_loss': '--on-controller-loss',
    'cpu_dma_latency_us': '--cpu-dma-latency-us',
}


def is_missing_ros(exc: ModuleNotFoundError) -> bool:
    """Return whether ``exc`` is a ROS 2 module (:data:`ROS_MODULES`) not installed."""
    return (exc.name or '').split('.')[0] in ROS_MODULES


def require_ros() -> None:
    """Raise ModuleNotFoundError, said in one line by gear_hil.cli.main, without ROS 2.

    For the verbs that start node processes (``run``, ``conformance``): each would fail
    on its own otherwise. Looks the modules up without importing them.
    """
    from importlib.util import find_spec

    for name in ('rclpy', 'std_msgs'):
        if find_spec(name) is None:
            raise ModuleNotFoundError(f'No module named {name!r}', name=name)


def add_run_options(p: argparse.ArgumentParser) -> None:
    """Add the options of one run (runway, times, params file) to ``p``."""
    p.add_argument('--grade', choices=['A', 'B', 'C', 'D', 'E', 'custom'],
                   help='runway roughness grade of Table 1 (default D); custom needs --sigma')
    p.add_argument('--sigma', type=float, help='custom roughness sigma, m (with --grade custom)')
    p.add_argument('--alpha', type=float, help='shaping-filter alpha, rad/m (default 0.127)')
    p.add_argument('--speed', type=float, help='taxi speed V, m/s (default 18)')
    p.add_argument('--duration', type=float, default=30.0, help='simulated time, s (default 30)')
    p.add_argument('--settle', type=float, default=5.0,
                   help='initial time left out of the statistics, s (default 5)')
    p.add_argument('--dt', type=float, default=0.001, help='step, s (default 0.001)')
    p.add_argument('--seed', type=int, help='runway random seed (default 0)')
    p.add_argument('--tracks', choices=['independent', 'delayed'],
                   help='three independent tracks, or mains on the nose track (a+b)/V later')
    p.add_argument('--coherence', type=float,
                   help='left/right main-track coherence, 0..1 (default 0)')
    p.add_argument('--params', metavar='FILE',
                   help='YAML with airframe / actuator / controller / runway sections')
    p.add_argument('--quiet', action='store_true', help='no progress bar')


def add_runway_source(p: argparse.ArgumentParser) -> None:
    """Add ``--profile`` / ``--bump`` (a measured or a bump runway) to ``p``."""
    source = p.add_mutually_exclusive_group()
    source.add_argument('--profile', metavar='FILE.csv',
                        help='measured runway: distance_m plus elevation_m or nose_m, '
                        'left_main_m, right_main_m columns (replaces the random runway)')
    source.add_argument('--bump', metavar='H,L,X0',
                        help='a 1-cos bump of height H and length L starting at X0 (m) on '
                        'every track (replaces the random runway)')


def add_controller_options(p: argparse.ArgumentParser) -> None:
    """Add ``--controller`` and ``--controller-params`` (the control law) to ``p``."""
    p.add_argument('--controller', metavar='NAME',
                   help='control law of --mode active: pid (default), skyhook, '
                   'compensated-skyhook, lqr (centralised), an installed entry point, or '
                   'module:Class (docs/controllers.md)')
    p.add_argument('--controller-params', metavar='FILE.yaml',
                   help="the law's parameters: nose, left_main, right_main sections and "
                   'all_gears (applied to the three first), or, for a centralised law (lqr), '
                   'its parameters at the top level; needs --controller')


def law_from_args(args: argparse.Namespace, config: SimConfig
                  ) -> tuple[SimConfig, LawSetup | None]:
    """Return the run configuration and the law of ``--controller`` (None: the PID).

    The PID's parameters stay in ``config.controller`` (``--controller-params`` over the
    ``controller`` section of ``--params``), so a ``--controller pid`` run is the default
    run; another law comes back as a :class:`~gear_control.laws.LawSetup`.
    """
    if args.controller is None:
        if args.controller_params is not None:
            raise CommandLineError('--controller-params needs --controller')
        return config, None
    if config.mode != 'active':
        raise CommandLineError('--controller needs --mode active (a passive run has no law)')
    if '' not in sys.path and os.getcwd() not in sys.path:
        sys.path.append(os.getcwd())  # as `python -m` has it: a law in the current folder
    spec = load_law(args.controller)
    data = load_sections(args.controller_params, spec.sections)
    where = f'{args.controller_params}: ' if args.controller_params else ''
    try:
        if spec.law_class is PidLaw:
            pid = from_mapping(ControllerParams, gear_sections(data), base=config.controller)
            return config.replace(controller=pid), None
        return config, LawSetup(spec, spec.params(data))
    except ParameterError as exc:
        raise ParameterError(exc.field, f'{exc.reason} ({where}controller '
                             f'{args.controller})') from None


def sim_config(params: str | None, mode: str, dt: float, duration: float, settle: float,
               grade: str | None = None, speed: float | None = None, seed: int | None = None,
               tracks: str | None = None, coherence: float | None = None,
               sigma: float | None = None, alpha: float | None = None) -> SimConfig:
    """Build the validated run configuration from the options' values.

    ``params`` is the YAML file of ``--params`` (or None); a runway value that is not None
    wins over the file's runway section.
    """
    data = load_sections(params, ('airframe', 'actuator', 'controller', 'runway'))
    runway = dict(data.get('runway') or {})
    flags = {'grade': grade, 'speed_m_per_s': speed, 'seed': seed,
             'tracks': tracks, 'coherence': coherence, 'sigma_m': sigma,
             'alpha_rad_per_m': alpha}
    runway.update({k: v for k, v in flags.items() if v is not None})  # flags win over the file
    plant = {k: data[k] for k in ('airframe', 'actuator') if k in data}
    mapping = {'plant': plant, 'runway': runway, 'mode': mode, 'dt_s': dt,
               'duration_s': duration, 'settle_s': settle}
    if 'controller' in data:
        mapping['controller'] = data['controller']
    return from_mapping(SimConfig, mapping)


def config_from_args(args: argparse.Namespace, mode: str) -> SimConfig:
    """Build the validated run configuration from parsed options (:func:`add_run_options`)."""
    return sim_config(args.params, mode, args.dt, args.duration, args.settle, grade=args.grade,
                      speed=args.speed, seed=args.seed, tracks=args.tracks,
                      coherence=args.coherence, sigma=args.sigma, alpha=args.alpha)


def summary_config(config: SimConfig) -> dict:
    """Return the configuration as reported in JSON output."""
    return {**config.to_dict(), 'n_steps': config.n_steps, 'settle_steps': config.settle_steps}


def summary(config: SimConfig, result: SimResult, law: LawSetup | None = None) -> dict:
    """Return the JSON document of one run: RMS table and configuration.

    A law other than the PID is named in the configuration (``law``, with its parameters
    as ``law_params``); the PID's parameters are ``controller``, as they always were.
    """
    doc = {**summary_config(config), **law_summary(law)}
    return {'rms': result.rms(), 'units': {k: u for k, _, u in ROWS}, 'config': doc}


def stability(config: SimConfig, law: LawSetup | None) -> dict:
    """Return the JSON block of the run's linearised closed-loop check (docs/controllers.md).

    ``checked`` is False for a passive run and for a law without ``linear_state_space()``;
    ``summary`` is the one line people read.
    """
    from gear_hil.sim.stability import law_stability

    name = 'pid' if law is None else law.name
    if config.mode != 'active':
        return {'checked': False, 'law': None, 'reason': 'a passive run has no control loop'}
    loop = law_stability(config.plant, law, config.controller, config.dt_s)
    if loop is None:
        return {'checked': False, 'law': name,
                'reason': f'linearised loop ({name}): not checked, the law has no '
                'linear_state_space()'}
    return {**loop.to_dict(), 'summary': loop.describe()}


def new_output(path: str | None, stem: str) -> Path:
    """Return the recording to create: ``path``, else ``bags/<stem>-<time>.mcap``.

    A path ending in ``.mcap`` is one MCAP file; any other (``run1``, ``run1/``) a rosbag2 bag
    folder, created new as ``ros2 bag record -o`` does (:mod:`gear_hil.bag.rosbag2`).
    Raises CommandLineError (``--out``) when it exists or its folder does not.
    """
    if path is None:
        path = Path('bags') / f'{stem}-{time.strftime("%Y%m%d-%H%M%S")}.mcap'
    if str(path).endswith(('/', os.sep)) and not is_bag_folder(path):
        raise CommandLineError(f'--out: {path} is a folder (it ends in a slash) named like a '
                               'file (.mcap): name the file without the slash, or the folder '
                               'without .mcap')
    path = Path(path)
    if path.is_dir():
        raise CommandLineError(
            f'--out: folder {path} exists; a bag folder is created new, as by ros2 bag record '
            f'-o (name a new one, e.g. {path / stem}/, or a file {path / stem}.mcap)')
    if path.exists() or path.is_symlink():
        raise CommandLineError(f'--out: {path} exists; recordings are never overwritten')
    if not path.parent.is_dir():
        raise CommandLineError(f'--out: directory {path.parent} does not exist')
    return path


def runway_source(args: argparse.Namespace, config: SimConfig):
    """Return (runway source or None, its description) from --profile / --bump."""
    from runway_gen import bump_profile, Profile, ProfileRunway

    speed, dt = config.runway.speed_m_per_s, config.dt_s
    wheelbase = config.plant.airframe.wheelbase_m
    if args.profile:
        profile = Profile.from_csv(args.profile)
        return ProfileRunway(profile, speed, dt, wheelbase), {'profile_csv': args.profile}
    if args.bump:
        try:
            height, length, start = (float(v) for v in args.bump.split(','))
        except ValueError:
            raise CommandLineError(f'--bump: expected H,L,X0 in metres, got {args.bump!r}'
                                   ) from None
        end = max(start + length, speed * (config.duration_s + 2 * dt))
        profile = bump_profile(height, length, start, end_m=end)
        return ProfileRunway(profile, speed, dt, wheelbase), {
            'bump': {'height_m': height, 'length_m': length, 'start_m': start}}
    return None, {'random': config.runway.grade}


def flag_message(exc: ParameterError) -> str:
    """Return the error line of ``exc``, naming the flag (:data:`FLAGS`) of its field."""
    flag = FLAGS.get(exc.field)
    return f'{flag}: {exc.reason}' if flag else str(exc)


def analyse(path: str, settle_s: float | None, partial: bool, progress=None,
            controller_state: bool = True):
    """Load ``path`` for the table and analyse it; the checks of the command line.

    ``controller_state``: read the controller state topics too (``Analysis.controller``).

    Returns
    -------
    (analysis.Run, analysis.Analysis)

    Raises
    ------
    GearHilError
        Missing, not MCAP, corrupt, unfinished (unless ``partial``), or no contract topic.

    """
    from gear_hil.analysis.signals import analyze, load, RESPONSES
    from gear_hil.base.errors import RecordingFormatError

    run = load(path, signals=RESPONSES.values(), controller_state=controller_state,
               progress=progress)
    if not run.finished and not partial:
        raise RecordingFormatError(
            f'{path}: the recording is unfinished (no MCAP footer: its writer was killed or '
            f'the file is cut short); gear-hil recover {path} OUT.mcap writes a complete '
            'copy, or --partial analyses what it holds')
    present = [name for name in RESPONSES.values() if len(run.signals.get(name, ())) > 0]
    if not present:
        raise RecordingFormatError(
            f'{path}: no messages on the contract topics /airframe/accel, /airframe/state, '
            '/gear/<gear>/strut; not a gear_hil recording?')
    try:
        return run, analyze(run, settle_s)
    except ValueError as exc:
        raise RecordingFormatError(f'{path}: {exc}') from None

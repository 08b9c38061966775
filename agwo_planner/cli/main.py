# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Entry point of the ``agwo`` command.

Each subcommand lives in its own module that exposes ``add_parser(subparsers)``;
``add_parser`` registers the subcommand and sets ``func`` (``func(args) -> int``)
as the parser default.  To add a subcommand, append its module to
``SUBCOMMAND_MODULES``.

Exit codes, the same for every subcommand: 0 success; 1 no safe path, a refused or
unverifiable mission, or a vehicle that refused or did not answer; 2 bad input: argparse
errors, every ``ValueError`` raised by the library (also a connection URL that cannot be
opened), files that cannot be read or written (``OSError``), and inputs too large
or too deep to handle (``MemoryError``, ``OverflowError``, ``RecursionError``; the
stated limits of :mod:`agwo_planner.limits` refuse them before work starts), each
reported as one line on stderr without a traceback.
"""

import argparse
import gc
import importlib
import os
from pathlib import Path
import re
import sys
import tempfile

#: Modules exposing ``add_parser(subparsers)``, in the order they appear in ``--help``.
SUBCOMMAND_MODULES = (
    'agwo_planner.cli.plan_cmd',
    'agwo_planner.cli.demo_cmd',
    'agwo_planner.cli.bench_cmd',
    'agwo_planner.cli.ros_demo_cmd',
    'agwo_planner.cli.mission_cmd',
)

EXIT_OK = 0
EXIT_BAD_INPUT = 2
#: Thresholds of the cyclic garbage collector in an ``agwo`` process (mypy's for its runs).
PROCESS_GC_THRESHOLD = (200_000, 30, 30)
#: A value such as ``-10.5,105.6,300`` or ``-5``: numbers (with commas), not an option.
_NEGATIVE_VALUE = re.compile(r'^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?(,[-+]?[\d.eE+-]*)*$')
#: Data folder of a source checkout (``../shared/data`` next to the repository), searched
#: after ``AGWO_DATA_DIR`` for rasters such as the Christmas DEM.
_CHECKOUT_DATA_DIR = Path(__file__).resolve().parents[2].parent / 'shared' / 'data'


def join_negative_values(argv):
    """
    Return ``argv`` with ``--option -10.5,105.6,300`` written as ``--option=-10.5,...``.

    argparse takes a value that starts with a minus sign for an option unless it is a
    single plain number, so every southern latitude and western longitude after
    ``--start-geo``, ``--goal-geo`` or ``--origin`` would need the ``=`` form; numbers
    (and comma-separated lists of numbers) after a long option are joined to it here.

    Parameters
    ----------
    argv : list of str
        Command-line arguments without the program name.

    Returns
    -------
    list of str
        The arguments, values joined to their options.

    """
    out = []
    for arg in argv:
        prev = out[-1] if out else ''
        if (_NEGATIVE_VALUE.match(arg) and prev.startswith('--') and '=' not in prev
                and prev != '--'):
            out[-1] = f'{prev}={arg}'
        else:
            out.append(arg)
    return out


def default_data_dirs():
    """
    Append the source checkout's ``../shared/data`` to ``AGWO_DATA_DIR`` when it exists.

    Folders already in ``AGWO_DATA_DIR`` are searched first, so a user setting wins.
    """
    folder = _CHECKOUT_DATA_DIR
    if not folder.is_dir():
        return
    current = [f for f in os.environ.get('AGWO_DATA_DIR', '').split(os.pathsep) if f]
    if str(folder) not in current:
        os.environ['AGWO_DATA_DIR'] = os.pathsep.join(current + [str(folder)])


def build_parser():
    """
    Return the ``agwo`` argument parser with every subcommand registered.

    Returns
    -------
    argparse.ArgumentParser
        The parser.

    """
    from agwo_planner import __version__

    parser = argparse.ArgumentParser(
        prog='agwo', description='UAV path planning with the Adaptive Grey Wolf Optimizer.')
    parser.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    subparsers.required = True
    for module_name in SUBCOMMAND_MODULES:
        importlib.import_module(module_name).add_parser(subparsers)
    return parser


def main(argv=None):
    """
    Run the ``agwo`` command and return its exit code.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name; default ``sys.argv[1:]``: the command line
        of the ``agwo`` process, which then also runs the cyclic garbage collector less
        often and not at its exit (see :data:`PROCESS_GC_THRESHOLD`).

    Returns
    -------
    int
        0 on success, 1 on no safe path or a refused mission, 2 on bad input.

    """
    if argv is not None:
        return _run(argv)
    # The imports of a plan (scipy, numba) create some 1e5 objects: with the default
    # threshold (700) the collector runs ~300 times during them, and the interpreter's
    # exit collects them all again (together ~0.3 s of a 1.3 s `agwo plan`).  Only the
    # process's own run is tuned; callers passing ``argv`` (tests) keep their settings.
    gc.set_threshold(*PROCESS_GC_THRESHOLD)
    try:
        return _run(None)
    finally:
        gc.freeze()         # exit: what is left is not traversed again (the OS frees it)


def _run(argv):
    parser = build_parser()
    default_data_dirs()
    argv = join_negative_values(sys.argv[1:] if argv is None else list(argv))
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:               # --help, --version and argparse errors
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    try:
        return int(args.func(args) or EXIT_OK)
    except ValueError as exc:
        message = str(exc)
    except OSError as exc:
        where = f': {_short(exc.filename)}' if getattr(exc, 'filename', None) else ''
        message = f'{exc.strerror or type(exc).__name__}{where}'
    except MemoryError:
        message = 'out of memory: the input is larger than this machine can handle'
    except (OverflowError, RecursionError) as exc:
        message = f'input out of range ({type(exc).__name__}: {exc})'
    message = ' '.join(message.split())
    print(f'agwo: error: {_short(message, 2000)}', file=sys.stderr)
    return EXIT_BAD_INPUT


def _short(text, limit=300):
    text = str(text)
    return text if len(text) <= limit else f'{text[:limit - 60]}...{text[-57:]}'


def check_output_file(path, option):
    """
    Raise ValueError unless ``path`` can be written as a file without creating a folder.

    Parameters
    ----------
    path : str
        The file name given by the user.
    option : str
        The option (``--json``) for the message.

    Raises
    ------
    ValueError
        If the folder does not exist, ``path`` is a folder, or either is not writable.

    """
    try:
        file = Path(path)
        folder = file.parent
        if file.is_dir():
            raise ValueError(f'{option}: {_short(path)} is a folder, expected a file name')
        if not folder.is_dir():
            raise ValueError(f'{option}: folder {_short(folder)} does not exist (create it '
                             'first)')
        existed = file.exists()
        with open(file, 'a', encoding='utf-8'):     # appending nothing changes nothing
            pass
        if not existed:
            file.unlink()
    except OSError as exc:
        raise ValueError(f'{option}: {_short(path)} cannot be written: '
                         f'{exc.strerror or type(exc).__name__}') from None


def check_output_dir(path, option):
    """
    Raise ValueError unless ``path`` is a writable folder or can be made in an existing one.

    Only the last folder of ``path`` may be missing (it is the one the user asked for).

    Parameters
    ----------
    path : str
        The folder given by the user.
    option : str
        The option (``--plot``) for the message.

    Raises
    ------
    ValueError
        If ``path`` is a file, its parent folder does not exist, or either is not writable.

    """
    try:
        folder = Path(path)
        if folder.exists() and not folder.is_dir():
            raise ValueError(f'{option}: {_short(path)} exists and is not a folder')
        target = folder if folder.is_dir() else folder.absolute().parent
        if not target.is_dir():
            raise ValueError(f'{option}: folder {_short(target)} does not exist (create it '
                             'first)')
        with tempfile.TemporaryFile(dir=target):
            pass
    except OSError as exc:
        raise ValueError(f'{option}: folder {_short(path)} cannot be written: '
                         f'{exc.strerror or type(exc).__name__}') from None


if __name__ == '__main__':
    sys.exit(main())

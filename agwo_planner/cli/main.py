# Copyright 2026 agwo_planner contributors
# SPDX-License-Identifier: Apache-2.0
"""
Entry point of the ``agwo`` command.

Each subcommand lives in its own module that exposes ``add_parser(subparsers)``;
``add_parser`` registers the subcommand and sets ``func`` (``func(args) -> int``)
as the parser default.  To add a subcommand, append its module to
``SUBCOMMAND_MODULES``.

Exit codes: 0 success, 2 bad input: argparse errors, every ``ValueError`` raised by
the library, files that cannot be read or written (``OSError``), and inputs too large
or too deep to handle (``MemoryError``, ``OverflowError``, ``RecursionError``; the
stated limits of :mod:`agwo_planner.limits` refuse them before work starts), each
reported as one line on stderr without a traceback.
"""

import argparse
import importlib
from pathlib import Path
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
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        0 on success, 2 on bad input.

    """
    parser = build_parser()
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

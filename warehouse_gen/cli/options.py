"""Options and error handling shared by every command (defined once)."""

from __future__ import annotations

import functools
import sys

import click

from labels import LabelConfigError, LabelInputError, MaterialError
from warehouse_gen.errors import BadInputError, ConfigError, DatasetExistsError, WhgenError
from warehouse_gen.loader import DatasetError, DatasetStateError

# Exit codes (the table in docs/commands.md): 0 success; 1 the command is right but the data or the
# system stops it (existing output, a damaged dataset, verify problems, I/O errors); 2 bad
# input (options, KEY=VALUE, configuration files, a DIR that holds no dataset, an index out
# of range, a file that is not what the option needs), as click's usage errors; 130 Ctrl-C.
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


class BadInput(click.ClickException):
    exit_code = EXIT_BAD_INPUT


class PathArg(click.Path):
    """``click.Path`` whose refusals (a file where a folder is needed, a folder for a file, a
    missing file) are one ``Error:`` line naming the argument (exit 2), like every other bad
    input, not click's usage block."""

    def fail(self, message, param=None, ctx=None):
        name = param.human_readable_name if param is not None else "path"
        raise BadInput(f"{name}: {message}")


def presets_option(f):
    return click.option(
        "--presets",
        "presets_path",
        type=PathArg(dir_okay=False),
        default=None,
        help="Presets file to read instead of the bundled datasets.yaml.",
    )(f)


def workers_option(f):
    return click.option(
        "--workers",
        type=click.IntRange(min=1),
        default=1,
        show_default=True,
        help="Worker processes; the output bytes do not depend on it.",
    )(f)


def backend_options(f):
    """``--backend`` and ``--scheduler``, shared by every command that runs shards."""
    f = click.option(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="Address of a running Dask scheduler (implies --backend dask).",
    )(f)
    return click.option(
        "--backend",
        type=click.Choice(["local", "dask"]),
        default="local",
        show_default=True,
        help="local: joblib processes; dask: a Dask cluster (--scheduler, or a temporary local one).",
    )(f)


#: What ``--overwrite`` replaces, per command (it means something else on each).
OVERWRITE_HELP = {
    "dataset": "Replace a different dataset in the output directory (only whgen's files are "
    "deleted, its label sets included).",
    "label": "Replace a label set of the same name that was built with other settings.",
    "picture": "Replace an existing picture file.",
    "plots": "With --plots: replace an existing picture file.",
    "export": "Replace existing output files (the .mtl of obj, the meshes/ of mitsuba).",
}


def overwrite_option(what: str):
    """``--overwrite`` with the help of ``what`` (a key of :data:`OVERWRITE_HELP`)."""
    return click.option("--overwrite", is_flag=True, help=OVERWRITE_HELP[what])


def json_option(f):
    return click.option("--json", "as_json", is_flag=True, help="Print JSON for machines.")(f)


def translate_errors(f):
    """Turn library exceptions into one clear message and an exit code, never a traceback."""

    @functools.wraps(f)
    def wrapper(*args, **kwargs):
        try:
            return f(*args, **kwargs)
        except ConfigError as err:
            raise BadInput(str(err)) from None
        except BadInputError as err:  # no such dataset, index out of range, unreadable mesh
            raise BadInput(str(err)) from None
        except DatasetExistsError as err:
            raise click.ClickException(str(err)) from None
        except WhgenError as err:  # damaged data, refused operations
            raise click.ClickException(str(err)) from None
        except (LabelInputError, MaterialError, LabelConfigError) as err:
            raise BadInput(str(err)) from None
        except DatasetStateError as err:  # the loader's damaged shard or stale labels
            raise click.ClickException(str(err)) from None
        except DatasetError as err:  # the loader asked for what is not there
            raise BadInput(str(err)) from None
        except OSError as err:
            name = f"{err.filename}: " if err.filename else ""
            raise click.ClickException(f"{name}{err.strerror or err}") from None
        except KeyboardInterrupt:
            click.echo("interrupted; run the same command again to resume", err=True)
            sys.exit(EXIT_INTERRUPTED)

    return wrapper

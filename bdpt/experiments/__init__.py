"""The paper's experiments: master images, the sampler grid on Dask, and the report.

Modules, in the order data flows: :mod:`~bdpt.experiments.grid` (tasks, keys, sampler
variants, settings), :mod:`~bdpt.experiments.store` (one checksummed file per finished
task), :mod:`~bdpt.experiments.cluster` (a Dask client), :mod:`~bdpt.experiments.run`
(submit what is not stored, store each as it finishes), :mod:`~bdpt.experiments.tasks`
(what the workers run), :mod:`~bdpt.experiments.master` (reference images),
:mod:`~bdpt.experiments.analysis` (errors and samples needed),
:mod:`~bdpt.experiments.figures` and :mod:`~bdpt.experiments.report` (the report),
:mod:`~bdpt.experiments.pipeline` and :mod:`~bdpt.experiments.cli` (``bdpt reproduce``).
"""

from .. import _missing

if _absent := _missing(("distributed", "dask")):
    raise ImportError(f"bdpt.experiments needs Dask ({', '.join(_absent)} missing); "
                      f"install it with: pip install 'lowdisc[experiments]'")

from .cli import add_parser  # noqa: E402
from .grid import SETTINGS, Setting, Task  # noqa: E402
from .run import run_tasks  # noqa: E402
from .store import ResultStore  # noqa: E402

__all__ = ["SETTINGS", "Setting", "Task", "ResultStore", "run_tasks", "add_parser"]

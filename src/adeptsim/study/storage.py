"""The RDB storage of a study, with every call safe from a Ctrl-C.

:class:`InterruptSafeRDBStorage` is Optuna's :class:`~optuna.storages.RDBStorage` whose
methods each run inside :func:`~.runguard.deferred`: a Ctrl-C that arrives while the storage
reads or commits is raised when the call returns.  Optuna's own clean-up of an interrupted
trial (it records the trial as failed before the interrupt goes on) then finds every
connection out of its transaction.  Without this, an interrupt inside SQLAlchemy's commit
could leave a connection holding SQLite's lock, and that clean-up waited on it for the whole
busy timeout (two minutes) before the command answered the Ctrl-C.

The class stays an ``RDBStorage``, so Optuna still puts its cache in front of it.
"""

from __future__ import annotations

import functools
import inspect

from optuna.storages import RDBStorage

from .runguard import deferred


def _deferring(method):
    @functools.wraps(method)
    def call(self, *args, **kwargs):
        with deferred():
            return method(self, *args, **kwargs)

    return call


class InterruptSafeRDBStorage(RDBStorage):
    """:class:`~optuna.storages.RDBStorage` whose calls hold a Ctrl-C until they return."""


for _name, _member in vars(RDBStorage).items():
    if inspect.isfunction(_member) and not _name.startswith("__"):
        setattr(InterruptSafeRDBStorage, _name, _deferring(_member))
del _name, _member

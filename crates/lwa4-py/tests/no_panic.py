"""The check of every garbage sweep (test_errors, test_controller, test_sim): a call with
junk arguments either returns or raises an ordinary exception; a Rust panic surfaces as
``pyo3_runtime.PanicException``, a ``BaseException``, and fails the test."""

from __future__ import annotations

import pytest

#: The exceptions a junk argument may raise: lwa4.Error (a ValueError), TypeError,
#: OSError (a junk path) and OverflowError (a huge int).
ERRORS = (ValueError, TypeError, OSError, OverflowError)


def no_panic(what: str, fn, *args, **kwargs) -> None:
    """Calls ``fn(*args, **kwargs)``; fails the test, naming ``what``, on anything but a
    return or one of ``ERRORS``."""
    try:
        fn(*args, **kwargs)
    except ERRORS:
        pass
    except BaseException as e:  # PanicException is a BaseException
        pytest.fail(f"{what} raised {type(e).__name__}: {e}")

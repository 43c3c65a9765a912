"""The ILS kernels' numba cache: current helper digest, a clean fall-back without a cache."""

import logging

import pytest

from solvers import _ils_kernel, _jit


def test_helper_digest_is_current():
    """numba keys a cached entry point on its own file only: when a helper file changes, the
    digest in _ils_kernel.py must change too, or stale machine code is loaded."""
    now = _jit.helper_digest("_ils_tour.py", "_ils_moves.py", "_jit.py")
    assert _ils_kernel.HELPER_SOURCES == now, (
        f"set HELPER_SOURCES = {now!r} in solvers/_ils_kernel.py (a helper file changed)")


def test_entry_points_are_cached_on_disk():
    for fn in (_ils_kernel.local_search, _ils_kernel.ils, _ils_kernel.build_table,
               _ils_kernel.nearest_tour):
        assert type(fn._cache).__name__ == "FunctionCache"


def test_kernel_falls_back_to_no_cache_with_one_warning(caplog, monkeypatch):
    calls = []

    def fake_njit(fn=None, **kw):
        calls.append(kw)
        if kw.get("cache"):
            raise RuntimeError("cannot cache function 'f': no locator available for file 'x'")
        return ("compiled", fn)

    def f(x):
        return x

    monkeypatch.setattr(_jit, "_warned", False)
    with caplog.at_level(logging.WARNING, logger="solvers._jit"):
        assert _jit.kernel(f, _njit=fake_njit) == ("compiled", f)
        assert _jit.kernel(f, _njit=fake_njit) == ("compiled", f)
    assert calls == [{"cache": True}, {}, {"cache": True}, {}]
    warnings = [r for r in caplog.records if "cannot cache" in r.getMessage()]
    assert len(warnings) == 1 and "NUMBA_CACHE_DIR" in warnings[0].getMessage()


def test_kernel_does_not_hide_other_errors():
    def fake_njit(fn=None, **kw):
        raise TypeError("bad")

    with pytest.raises(TypeError):
        _jit.kernel(lambda x: x, _njit=fake_njit)

"""A Ctrl-C that arrives inside compiled code surfaces as a SystemError: still an interrupt."""

from __future__ import annotations

import pytest

from ffplan.cli import app, commands


def _compiled_call_interrupted(args: object) -> int:
    """What numba's dispatcher raises when a signal handler's exception is pending."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as pending:
        raise SystemError("CPUDispatcher(nearest) returned a result with an exception set") \
            from pending


def test_a_systemerror_carrying_an_interrupt_exits_130_with_one_line(monkeypatch, capsys):
    monkeypatch.setattr(commands, "cmd_info", _compiled_call_interrupted)
    code = app.main(["info", "paper_planar_2dof"])
    err = capsys.readouterr().err
    assert code == 130
    assert err.strip().splitlines() == [
        "ffplan: interrupted (Ctrl-C); nothing half-written was left"]


def test_an_unrelated_systemerror_is_still_an_internal_error(monkeypatch, capsys):
    def broken(args: object) -> int:
        raise SystemError("something else")

    monkeypatch.setattr(commands, "cmd_info", broken)
    assert app.main(["info", "paper_planar_2dof"]) == 3
    assert "internal error" in capsys.readouterr().err


@pytest.mark.parametrize("depth", [1, 3])
def test_the_interrupt_is_found_through_chained_exceptions(depth: int):
    err: BaseException = KeyboardInterrupt()
    for _ in range(depth):
        wrapped = RuntimeError("wrapped")
        wrapped.__context__ = err
        err = wrapped
    assert app._raised_by_interrupt(err)
    assert not app._raised_by_interrupt(RuntimeError("plain"))

"""Ctrl-C held back to checkpoints (:mod:`dnfsim.interrupt`): recorded inside the block,
raised at a checkpoint or at the block's end, never inside; Python's handler back after."""

from __future__ import annotations

import signal
import threading
from pathlib import Path

import pytest

import nav
from dnfsim import interrupt
from dnfsim.interrupt import interrupted
from tests.conftest import SCENARIOS


def test_a_ctrl_c_waits_for_the_checkpoint():
    reached = []
    with pytest.raises(KeyboardInterrupt), interrupt.held():
        signal.raise_signal(signal.SIGINT)  # as a terminal's Ctrl-C: Python runs the handler
        reached.append("after the signal")  # ... at once, and it only records the request
        interrupt.checkpoint()
        reached.append("after the checkpoint")
    assert reached == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_ctrl_c_no_checkpoint_took_is_raised_at_the_end_of_the_block():
    with pytest.raises(KeyboardInterrupt), interrupt.held():
        signal.raise_signal(signal.SIGINT)
    interrupt.checkpoint()  # outside a block: nothing to raise


def test_without_a_ctrl_c_nothing_is_raised_and_nothing_stays_recorded():
    with interrupt.held():
        interrupt.checkpoint()
    with pytest.raises(KeyboardInterrupt):  # Python's own handler again: raised at once
        signal.raise_signal(signal.SIGINT)


def test_another_handler_or_thread_is_left_alone():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # e.g. a batch worker
    try:
        with interrupt.held():
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
    seen = []

    def worker() -> None:
        with interrupt.held():  # signal handlers belong to the main thread
            seen.append(signal.getsignal(signal.SIGINT))

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join()
    assert seen == [signal.default_int_handler]


def test_an_error_raised_while_ctrl_c_unwinds_is_the_interruption():
    """A library's cleanup that fails as the KeyboardInterrupt passes through it (seen once:
    matplotlib's renderer interrupted while drawing) ends the run as interrupted (130, no
    traceback); an error with no Ctrl-C behind it is still one."""

    def cleanup_fails_during_ctrl_c() -> None:
        try:
            raise KeyboardInterrupt
        finally:
            raise AttributeError("'RendererAgg' object has no attribute 'draw_path'")

    with pytest.raises(AttributeError) as during:
        cleanup_fails_during_ctrl_c()
    assert interrupted(during.value)
    try:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as ctrl_c:
            raise RuntimeError("wrapped") from ctrl_c
    except RuntimeError as wrapped:
        assert interrupted(wrapped)
    assert not interrupted(AttributeError("a plain bug"))
    assert interrupted(KeyboardInterrupt())


def test_a_ctrl_c_during_a_runs_figures_lets_the_figure_being_drawn_finish(tmp_path, monkeypatch):
    """The run's figures are drawn with Ctrl-C held (dnfsim.runner.run_case): a Ctrl-C
    pressed inside matplotlib's savefig ends the run after that figure is written, never
    inside matplotlib, and no further figure is started."""
    from matplotlib.figure import Figure

    from dnfsim.runner import run_case

    saved: list[str] = []
    savefig = Figure.savefig

    def pressed_while_saving(self, path, *args, **kwargs):
        if not saved:
            signal.raise_signal(signal.SIGINT)  # Python runs the handler at once: here
        savefig(self, path, *args, **kwargs)
        saved.append(Path(path).name)

    monkeypatch.setattr(Figure, "savefig", pressed_while_saving)
    scenario = nav.load_scenario(SCENARIOS / "paper.toml")
    with pytest.raises(KeyboardInterrupt):
        run_case(scenario, "kinematic", tmp_path, log=False, figures=True)
    assert len(saved) == 1 and (tmp_path / saved[0]).stat().st_size > 0
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

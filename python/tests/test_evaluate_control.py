"""evaluate() answers Ctrl-C within about a second, reports progress, and gives the same
results however its work is chunked."""

import _thread
import gc
import shutil
import signal
import threading
import time

import pytest

import modevo

SHORT = "[evaluation]\nsettle_time = 0.5\nduration = 1.0\n[development]\nmax_modules = 8\n"


def plain(evals):
    out = []
    for e in evals:
        d = e.to_dict()
        d.pop("wall_time_s")
        out.append(d)
    return out


def test_progress_is_reported_and_results_do_not_depend_on_chunks():
    config = modevo.Config.from_toml(SHORT)
    gs = modevo.Genome.random_many(10, 4, config)
    calls = []
    evals = modevo.evaluate(gs, config, threads=2, progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (10, 10)
    assert all(t == 10 for _, t in calls)
    assert [d for d, _ in calls] == sorted({d for d, _ in calls})  # increasing
    one_by_one = [modevo.evaluate(g, config, threads=1)[0] for g in gs]
    assert plain(evals) == plain(one_by_one)


def test_progress_exception_stops_the_evaluation():
    config = modevo.Config.from_toml(SHORT)
    gs = modevo.Genome.random_many(6, 4, config)

    def stop(done, total):
        raise RuntimeError(f"stop at {done}/{total}")

    with pytest.raises(RuntimeError, match="stop at"):
        modevo.evaluate(gs, config, progress=stop)


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals go to the main thread")
def test_ctrl_c_interrupts_within_a_second():
    config = modevo.Config.from_toml(SHORT)
    gs = modevo.Genome.random_many(60, 9, config)
    # Ctrl-C as a user's shell delivers it: Python's own SIGINT handler, whatever an
    # earlier test in this process installed, and no garbage whose finalizer could swallow
    # the KeyboardInterrupt while evaluate() runs.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    gc.collect()
    timer = threading.Timer(1.0, _thread.interrupt_main)
    t0 = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            modevo.evaluate(gs, config, threads=2)
            # Without the check the whole batch finishes first; then the interrupt
            # arrives here (or later), far too late for the assertion below.
            time.sleep(5)
        elapsed = time.perf_counter() - t0
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    assert elapsed < 2.0, f"KeyboardInterrupt after {elapsed:.2f} s (interrupt sent at 1.0 s)"
    # The module still works afterwards.
    assert modevo.evaluate(gs[0], config)[0].stable in (True, False)


RUN = """
[experiment]
seed = 5
population = 8
generations = 2

[evaluation]
settle_time = 0.5
duration = 1.0

[development]
max_modules = 8
"""


def interrupted_after(delay, call):
    """Calls `call` with Ctrl-C sent `delay` s in; returns the seconds until
    KeyboardInterrupt came out of it (see test_ctrl_c_interrupts_within_a_second)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    gc.collect()
    timer = threading.Timer(delay, _thread.interrupt_main)
    t0 = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
            time.sleep(10)  # without the check, the interrupt lands here, far too late
        return time.perf_counter() - t0
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)


@pytest.mark.skipif(threading.current_thread() is not threading.main_thread(), reason="signals go to the main thread")
def test_ctrl_c_stops_a_run_within_a_fraction_of_a_second_and_the_folder_stays_resumable(tmp_path):
    """A generation takes about a second here (3 s for generation 0); Ctrl-C is answered
    once the runs in flight end, a tenth of a second or so."""
    config = modevo.Config.from_toml(RUN)
    # Generation 0 of create: interrupted, it leaves nothing behind.
    elapsed = interrupted_after(0.1, lambda: modevo.Run.create(config, tmp_path / "c", threads=1))
    assert elapsed < 0.6, f"create: KeyboardInterrupt after {elapsed:.2f} s (sent at 0.1 s)"
    assert not (tmp_path / "c").exists()
    # A generation of advance: the one in flight is lost, nothing else.
    modevo.Run.create(config, tmp_path / "r", threads=1).close()
    shutil.copytree(tmp_path / "r", tmp_path / "clean")
    run = modevo.Run.open(tmp_path / "r", threads=1)
    elapsed = interrupted_after(0.1, lambda: run.advance(1))
    assert elapsed < 0.6, f"advance: KeyboardInterrupt after {elapsed:.2f} s (sent at 0.1 s)"
    assert run.generation == 0
    assert len((tmp_path / "r" / "generations.csv").read_text().splitlines()) == 2  # header, generation 0
    # The handle went back to its checkpoint: the retry is the uninterrupted generation 1.
    run.advance(1)
    clean = modevo.Run.open(tmp_path / "clean", threads=1)
    clean.advance(1)
    assert run.population == clean.population
    assert (tmp_path / "r" / "fronts.jsonl").read_text() == (tmp_path / "clean" / "fronts.jsonl").read_text()

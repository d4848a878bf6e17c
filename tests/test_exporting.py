"""server/exporting.py: exports in processes of their own, under a deadline that stops them."""

import threading
import time

import pytest

from renderer import formats
from renderer.errors import LimitError
from renderer.ramp.presets import PRESETS
from server.exporting import ExportRunner, ExportTimeoutError

DOC = PRESETS["lander-two-tone"].to_dict()


@pytest.fixture
def runner():
    r = ExportRunner(1)
    yield r
    r.close()


def test_a_file_comes_back_as_the_writer_wrote_it(runner):
    values = formats.resolve("shd", {})
    assert runner.run([DOC], "shd", values, 30) == formats.write(PRESETS["lander-two-tone"], "shd")


def test_a_process_outlives_the_thread_that_started_it(runner):
    """Request threads come and go; the process they started stays for the next export."""
    started = threading.Thread(target=runner.run, args=([DOC], "json", {"width": None}, 30))
    started.start()
    started.join()
    time.sleep(1.5)
    (worker,) = runner._idle
    assert worker.process.is_alive()
    assert runner.run([DOC], "json", {"width": None}, 30).startswith(b"{")


def test_the_writers_error_comes_back_as_itself(runner):
    values = formats.resolve("atlas", {"row_height": "64", "padding": "16"})
    with pytest.raises(LimitError) as info:
        runner.run([DOC] * 64, "atlas", values, 30)
    assert info.value.field == "row_height" and "over the limit of 4096" in info.value.message


def test_past_the_deadline_the_process_is_stopped(runner):
    runner.run([DOC], "json", {"width": None}, 30)  # started, so the clock is the export's
    (worker,) = runner._idle
    values = formats.resolve("tam", {"size": "1024", "tones": "9"})  # ~1 s of work
    t0 = time.perf_counter()
    with pytest.raises(ExportTimeoutError) as info:
        runner.run([DOC], "tam", values, 0.2)
    assert time.perf_counter() - t0 < 1.0
    assert "after 0.2 s, the limit (export_timeout_s)" in info.value.message
    assert not worker.process.is_alive() and runner._idle == []
    assert runner.run([DOC], "json", {"width": None}, 30).startswith(b"{")

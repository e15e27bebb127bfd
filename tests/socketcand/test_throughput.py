"""Conservative lower bounds on the endpoint's throughput (figures: throughput.py).

The ECU sends about 223 frames/s (Status + Speeds every 10 ms, 2 frames every 100 ms, 3 every s) and
takes 100-200 frames/s; these bounds sit an order of magnitude above that so a loaded machine
still passes.
"""

from __future__ import annotations

import logging

from throughput import latency, out_pycan, out_raw, roundtrip


def test_out_5k_frames_per_s_lossless(tmp_path):
    fps, lost = out_raw(tmp_path, 1.5, 5)
    assert fps > 3000 and lost == 0


def test_python_can_client_keeps_up_with_5k(tmp_path):
    logging.getLogger("can").setLevel(logging.ERROR)
    fps, lost = out_pycan(tmp_path, 1.5, 5)
    assert fps > 3000 and lost == 0


def test_roundtrip_and_latency(tmp_path):
    assert roundtrip(tmp_path, 1.0) > 5000
    median_ms, p99_ms = latency(tmp_path, 200)
    assert median_ms < 20 and p99_ms < 100

"""Vallen recordings as the hardware writes them: times, settings, continuous mode, counts, and
the hit-by-hit check against the hardware (docs/hits.md "Vallen files").

No real pair is bundled. The pairs here are written with vallenae's writers by
aetools.hits.vallen_synthetic: a synthetic recording with known truth, the "hardware" hits by an
independent numpy path (Vallen's DDT rule, vallenae's feature functions on each hit, the
half-wave counts), the acquisition setup in the layout of vallenae's example files. Where
vallenae's real example recordings are at hand (AETOOLS_VALLENAE_EXAMPLES=the sdist's
examples/ directory: pip download vallenae==0.14.0 --no-binary :all: --no-deps), the last tests
check the numbers docs/hits.md quotes on them."""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from aetools.cli import main

vae = pytest.importorskip("vallenae")

from aetools.hits.compare import compare_hits  # noqa: E402
from aetools.hits.counting import count_half_waves  # noqa: E402
from aetools.hits.vallen import detect_tradb_hits  # noqa: E402
from aetools.hits.vallen_synthetic import (  # noqa: E402
    half_wave_counts,
    write_continuous_pridb,
    write_vallen_pair,
)
from aetools.io.vallen import load_pridb_hits, load_tradb  # noqa: E402
from aetools.io.vallen_settings import read_vallen_settings  # noqa: E402


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    return write_vallen_pair(tmp_path_factory.mktemp("vallen"), name="rec")


@pytest.fixture(scope="module")
def pair10(tmp_path_factory):
    return write_vallen_pair(tmp_path_factory.mktemp("vallen10"), feature_oversampling=2)


@pytest.fixture(scope="module")
def long_record(tmp_path_factory):
    """One 25 ms hit in one record, as the steel plate's: a 500-sample pretrigger of 6.9 uV
    noise, then the hit and its coda fill the record."""
    return write_vallen_pair(
        tmp_path_factory.mktemp("long"),
        name="long",
        duration=0.05,
        rate=40.0,
        decay=(3e-3, 4e-3),
        amplitude_min=0.02,
        min_gap=0.0,
        seed=3,
    )


@pytest.fixture(scope="module")
def cont(tmp_path_factory):
    return write_continuous_pridb(tmp_path_factory.mktemp("cont"), duration=1.0)


def test_tradb_sample_times_are_vallenaes(pair):
    """Every record's samples sit at its trigger time plus vallenae's read_wave time axis
    (which starts at -pretrigger / fs), to < 5 us; and the re-detected arrivals equal the
    hardware's."""
    sig = load_tradb(pair.tradb)
    t_sig = sig.times()
    with vae.io.TraDatabase(str(pair.tradb)) as db:
        for rec in db.iread():
            _, t_axis = db.read_wave(rec.trai)
            t_true = rec.time + t_axis
            i0 = int(round((t_true[0] - sig.t0) * sig.fs))
            np.testing.assert_allclose(t_sig[i0 : i0 + rec.samples], t_true, atol=5e-6, rtol=0)
            np.testing.assert_allclose(sig.values[i0 : i0 + rec.samples], rec.data)
    hits = detect_tradb_hits(pair.tradb)
    hw = load_pridb_hits(pair.pridb)
    assert len(hits) == len(hw) == len(pair.hardware) >= 5
    assert np.max(np.abs(hits["time"].to_numpy() - hw["time"].to_numpy())) < 5e-6
    assert np.max(np.abs(hits["time"].to_numpy() - pair.hardware["time"].to_numpy())) < 5e-6


def test_pretrigger_noise_accepts_the_hardware_threshold(long_record):
    """A record filled by its hit: the noise is its pretrigger's (truth 6.9 uV), not the
    coda's, and the hardware's 40 dB_AE threshold is accepted (main took the coda: 296 uV,
    'use at least 59.0 dB_AE')."""
    from aetools.hits import detect_hits

    sig = load_tradb(long_record.tradb)
    h = detect_hits(sig, threshold_db=40.0, timing="ddt", ddt=250e-6)
    noise = h.attrs["noise"]
    assert noise["method"] == "pretrigger"
    assert h.attrs["noise_rms"] == pytest.approx(6.9e-6, rel=0.1)
    assert len(h) == 1
    res = CliRunner().invoke(main, ["hits", str(long_record.tradb), "--threshold", "40"])
    assert res.exit_code == 0, res.output
    assert "first half of the pretrigger of 1 record" in res.output


def test_settings_come_from_the_files(pair, tmp_path):
    s = read_vallen_settings(pair.tradb)
    c = s.channel(1)
    assert (c.ddt, c.rearm_time, c.pretrigger, c.samplerate) == (250e-6, 2e-3, 500, 5e6)
    assert c.threshold == pytest.approx(1e-4, rel=1e-3)
    assert s.continuous_mode is False and s.feature_clock == pytest.approx(2e-7)
    hits = detect_tradb_hits(pair.tradb)
    st = hits.attrs["channels"][1]["settings"]
    assert (st["timing"], st["hdt"], st["hlt"]) == ("ddt", 250e-6, 2e-3)
    assert st["threshold"] == pytest.approx(1e-4, rel=1e-3)
    # --settings-from: another .pridb's setup (DDT 1 ms) is used instead of the sibling's
    other = write_vallen_pair(tmp_path, name="other", ddt=1e-3)
    res = CliRunner().invoke(main, ["hits", str(pair.tradb), "--settings-from", str(other.pridb)])
    assert res.exit_code == 0, res.output
    assert "DDT 1000 us" in res.output and "Vallen settings from other.pridb" in res.output


def test_analyze_reads_a_tradb_as_the_hardware_set_it_up(pair):
    """`aetools analyze rec.tradb`: its records, with zeros between them (95 % of the samples
    here), are a waveform (main called them an energy: 0.003 crossings per sample of the
    whole record, and gave "AE type I, confidence 0.81" for the zeros and bursts), and the hits
    are found at the acquisition's threshold and DDT, as `aetools hits` finds them (main: 6 x
    the noise); a threshold given replaces the acquisition's."""
    import aetools
    from aetools.hits.kind import signal_kind
    from aetools.report import header_lines

    kind = signal_kind(load_tradb(pair.tradb))
    assert kind.is_waveform and kind.crossing_rate > 0.1
    r = aetools.analyze(str(pair.tradb), channel=1, fits=False, lyapunov=False, classify=False)
    st = r.hits.attrs["settings"]
    assert st["threshold"] == pytest.approx(pair.settings["threshold"], rel=1e-3)
    assert (st["timing"], st["hdt"], st["hlt"]) == ("ddt", 250e-6, 2e-3)
    assert len(r.hits) == len(pair.hardware) == len(detect_tradb_hits(pair.tradb))
    text = "\n".join(header_lines(r))
    assert "acquisition settings from rec.pridb and rec.tradb: channel 1: threshold 40.0" in text
    given = aetools.analyze(
        str(pair.tradb), channel=1, threshold_db=55.0, fits=False, lyapunov=False, classify=False
    )
    assert given.hits.attrs["settings"]["threshold_db"] == pytest.approx(55.0)
    assert given.hits.attrs["settings"]["timing"] == "ddt"  # the timing stays the hardware's
    assert "threshold as given" in "\n".join(header_lines(given))
    assert len(given.hits) < len(r.hits)


def test_redetection_reproduces_the_hardware_catalogue(pair, tmp_path):
    """The Done-when check: every hardware hit matched, amplitude, duration and energy within
    1 %, the counts equal (Vallen's half-wave rule), arrival < 5 us; the crossing rule counts
    more."""
    sw = detect_tradb_hits(pair.tradb)
    c = compare_hits(sw, load_pridb_hits(pair.pridb))
    assert c.n_matched == c.n_software == c.n_hardware == len(pair.hardware)
    assert len(c.unmatched_software) == len(c.unmatched_hardware) == 0
    for f in ("amplitude", "duration", "energy", "rise_time", "signal_strength"):
        assert abs(c.feature(f).largest) < 0.01, f
    assert abs(c.feature("time").largest) < 5e-6
    assert c.feature("counts").largest == 0.0
    assert c.feature("counts_crossings").median > 0
    out = tmp_path / "c.json"
    res = CliRunner().invoke(
        main, ["hits", str(pair.tradb), "--compare", str(pair.pridb), "--json", str(out)]
    )
    assert res.exit_code == 0, res.output
    assert "hit-by-hit against the hardware: " in res.output
    assert "unmatched hardware hits: none" in res.output
    doc = json.loads(out.read_text())
    amp = next(f for f in doc["comparison"]["features"] if f["feature"] == "amplitude")
    assert abs(amp["largest"]) < 0.01 and doc["comparison"]["n_matched"] == len(pair.hardware)


def test_a_finer_feature_clock_gives_larger_peaks_and_counts(pair10):
    """The hardware's features on a 2x finer clock than its records (as a 10 MHz AMSY-6 feature
    clock with 5 MHz records): the records hold a subset of its samples, so their peak and
    half-wave counts are never above the hardware's, and some are below."""
    from aetools.hits.vallen_synthetic import ADC_UV

    sw = detect_tradb_hits(pair10.tradb)
    hw = load_pridb_hits(pair10.pridb)
    c = compare_hits(sw, hw)
    assert c.n_matched == len(pair10.hardware)
    d_amp, d_cnt = c.pairs["d_amplitude"].to_numpy(), c.pairs["d_counts"].to_numpy()
    # the writers' steps: the pridb's amplitude is truncated to ADC_uV, the records rounded
    # to TR_mV (max |u| / 32000)
    lsb = np.max(np.abs(pair10.truth.values)) / 32000
    step = (ADC_UV * 1e-6 + lsb) / hw["amplitude"].to_numpy()[c.pairs["row_hardware"]]
    assert np.all(d_amp <= step) and np.all(d_cnt <= 0)
    assert np.sum(d_amp < -step) >= 2 and d_cnt.min() < 0


def test_continuous_mode_pridb_answers_in_words(cont, tmp_path):
    """Fixed-length continuous-mode records (some below the threshold) are not hits: no
    catalogue, an answer in words, exit 0 (main: a traceback from the gamma fit of waiting times
    that are all 10 ms). Recognised from the setup, and from the records alone."""
    out = tmp_path / "x.json"
    res = CliRunner().invoke(main, ["hits", str(cont.pridb), "--json", str(out)])
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output
    assert "continuous-mode records of 10 ms" in res.output and "not hits" in res.output
    assert "below the 40.0 dB_AE threshold" in res.output and not out.exists()
    bare = tmp_path / "bare.pridb"
    shutil.copy(cont.pridb, bare)
    with sqlite3.connect(bare) as con:
        con.execute("DELETE FROM acq_setup")
    h = load_pridb_hits(bare)
    assert len(h) == 0 and h.attrs["continuous_mode"]
    assert "fixed length, no gaps" in h.attrs["message"]
    # the waveforms are a stream: hits re-detected there, the noise from its quiet windows
    hits = detect_tradb_hits(cont.tradb)
    assert len(hits) > 0 and hits.attrs["noise"]["method"] == "quiet windows"
    assert hits.attrs["noise_rms"] == pytest.approx(6.9e-6, rel=0.1)
    assert any("continuous mode" in n for n in hits.attrs["channels"][1]["notes"])


def test_status_records_are_kept_out(pair):
    h = load_pridb_hits(pair.pridb)
    assert len(h) == len(pair.hardware) and h.attrs["n_status"] >= 2
    res = CliRunner().invoke(main, ["hits", str(pair.pridb)])
    assert res.exit_code == 0 and "status records: not hits, left out" in res.output


def test_half_wave_rule():
    """A positive half-wave with two maxima above the threshold is one count (two crossings);
    the numba rule equals the generator's vectorised one on noisy bursts."""
    x = np.array([0.0, 1.2, 0.8, 1.3, 0.2, -0.5, 1.1, -0.1, 0.5, 1.4, 0.0])
    c, cp = count_half_waves(x, [1], [9], [9], [1.0])
    assert (c[0], cp[0]) == (3, 3)  # 1.2 (and 1.3 in the same half-wave), 1.1, 1.4
    crossings = int(np.sum((x[:-1] < 1.0) & (x[1:] >= 1.0)))
    assert crossings == 4
    rng = np.random.default_rng(0)
    for seed in range(5):
        t = np.arange(3000) / 5e6
        u = np.exp(-t / 2e-4) * np.sin(2 * np.pi * 150e3 * t) * 1e-3
        u += rng.standard_normal(t.size) * 2e-5
        a = np.flatnonzero(np.abs(u) >= 1e-4)
        first, last = a[0], a[-1]
        peak = first + int(np.argmax(np.abs(u[first : last + 1])))
        c, cp = count_half_waves(u, [first], [last], [peak], [1e-4])
        assert (c[0], cp[0]) == half_wave_counts(u[first : last + 1], 1e-4), seed


def test_matching_is_one_to_one_nearest_within_tolerance():
    import pandas as pd

    sw = pd.DataFrame({"channel": [1, 1, 1, 2], "time": [1.0, 1.000004, 2.0, 1.0]})
    hw = pd.DataFrame({"channel": [1, 1, 2], "time": [1.000001, 3.0, 1.00002]})
    for t in (sw, hw):
        t["amplitude"] = 1.0
    c = compare_hits(sw, hw, tolerance=10e-6)
    assert c.n_matched == 1
    assert c.pairs["time_software"].tolist() == [1.0]
    assert sorted(c.unmatched_software["time"]) == [1.0, 1.000004, 2.0]  # ch 2: 20 us apart
    assert sorted(c.unmatched_hardware["time"]) == [1.00002, 3.0]
    u = c.unmatched_software.set_index(["channel", "time"])["nearest_other"]
    assert u[(1, 1.000004)] == pytest.approx(3e-6) and u[(2, 1.0)] == pytest.approx(-2e-5)


# Real recordings (vallenae's examples), when at hand.
EXAMPLES = os.environ.get("AETOOLS_VALLENAE_EXAMPLES")
real = pytest.mark.skipif(
    not EXAMPLES or not Path(EXAMPLES, "steel_plate", "sample.pridb").exists(),
    reason="AETOOLS_VALLENAE_EXAMPLES (vallenae's sdist examples/) not set",
)


@real
def test_steel_plate_against_its_hardware():
    d = Path(EXAMPLES) / "steel_plate"
    sw = detect_tradb_hits(d / "sample.tradb")
    c = compare_hits(sw, load_pridb_hits(d / "sample.pridb"))
    assert c.n_matched == 4 and abs(c.feature("time").largest) < 5e-6
    assert abs(c.feature("amplitude").largest) < 0.004
    assert abs(c.feature("duration").largest) < 1e-4 and abs(c.feature("energy").largest) < 1e-4
    # Vallen's own TR features (sample.trfdb): CNTS = CTP + FR (Dur - RT), and CTP.
    con = sqlite3.connect(d / "sample.trfdb")
    trf = {r[0]: r[1:] for r in con.execute("SELECT TRAI, RT, Dur, CTP, FR FROM trf_data")}
    for row in sw.itertuples():
        rt, dur, ctp, fr = trf[row.trai]
        assert row.counts == round(ctp + fr * 1e-3 * (dur - rt))
        assert row.counts_to_peak == ctp
    for ch, info in sw.attrs["channels"].items():
        assert 4e-6 < info["noise_rms"] < 5.5e-6, ch  # the hardware's hit RMS: 4.8-5.1 uV


@real
def test_bearing_is_continuous_with_a_quiet_end():
    d = Path(EXAMPLES) / "bearing"
    h = load_pridb_hits(d / "bearing.pridb")
    assert len(h) == 0 and "490 continuous-mode records of 10 ms" in h.attrs["message"]
    hits = detect_tradb_hits(d / "bearing.tradb")
    assert hits.attrs["noise_rms"] == pytest.approx(6.5e-6, rel=0.05)

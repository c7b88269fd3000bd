"""The waveform path: signal-kind test, energy envelope, analyze and the CLI, Vallen files."""

from __future__ import annotations

import json
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import aetools
from aetools.cli import main
from aetools.errors import MissingDependencyError, ParameterError
from aetools.hits import detect_hits, synthetic_ae
from aetools.hits.kind import signal_kind
from aetools.signal import Signal

SAMPLES = Path(__file__).resolve().parent.parent / "data" / "samples"
WAVE = SAMPLES / "synthetic_ae.wav"


@pytest.fixture(scope="module")
def wave():
    return synthetic_ae(0.05, seed=5)


@pytest.mark.parametrize(
    "name", ["synthetic.csv", "synthetic.wav", "sim_k0_case1i.csv", "sim_ve_case1i.csv"]
)
def test_bundled_energy_samples_are_energy(name):
    """The simulator's R_AE (sim_*.csv, written by the simulator) and the event fixtures."""
    from aetools.io import load_signal

    assert signal_kind(load_signal(SAMPLES / name)).kind == "energy"


def test_waveforms_are_waveforms(wave):
    assert signal_kind(wave.values).kind == "waveform"
    # A pure carrier and noise alone are waveforms too; a rectified waveform is not.
    t = np.arange(100_000) / 2e6
    assert signal_kind(np.sin(2 * np.pi * 150e3 * t)).kind == "waveform"
    assert signal_kind(np.abs(wave.values)).kind == "energy"
    # A random walk (signed, slow): too few zero crossings.
    walk = np.cumsum(np.random.default_rng(0).standard_normal(1_000_000))
    assert signal_kind(walk - walk.mean()).kind == "energy"


def test_envelope_mean_square_and_hilbert(wave):
    x = wave.values
    env = aetools.envelope(x, 100e-6, fs=wave.fs)
    w = 200
    ref = np.mean(x[: (x.size // w) * w].reshape(-1, w) ** 2, axis=1)
    np.testing.assert_allclose(env.values, ref, rtol=1e-12)
    assert env.dt == pytest.approx(1e-4) and env.source["envelope_samples"] == w
    # Chunked = whole; the Hilbert envelope has the same mean power (narrow-band signal).
    part = aetools.envelope(x, 100e-6, fs=wave.fs, chunk=4096)
    np.testing.assert_allclose(part.values, env.values, rtol=1e-12)
    hil = aetools.envelope(x, 100e-6, fs=wave.fs, method="hilbert", chunk=30_000)
    assert hil.values.sum() == pytest.approx(env.values.sum(), rel=0.02)
    whole = aetools.envelope(x, 100e-6, fs=wave.fs, method="hilbert", chunk=10**7)
    np.testing.assert_allclose(hil.values, whole.values, rtol=1e-3, atol=1e-3 * env.values.max())


def test_analyze_takes_the_waveform_path(wave):
    res = aetools.analyze(wave.values, fs=wave.fs, fits=False, lyapunov=False, classify=False)
    assert res.signal_kind["kind"] == "waveform"
    assert len(res.hits) == len(wave.bursts)
    assert res.signal.source["format"] == "envelope"
    # Each burst is one envelope event at the hit threshold's min_drop, not one per half-cycle.
    assert abs(res.n_events - len(wave.bursts)) <= 2
    d = res.to_dict()
    assert d["hits"]["count"] == len(wave.bursts) and d["signal_kind"]["kind"] == "waveform"
    # Forced energy: the old behaviour (carrier half-cycles are "events").
    old = aetools.analyze(
        wave.values, fs=wave.fs, fits=False, lyapunov=False, classify=False, signal_kind="energy"
    )
    assert old.hits is None and old.n_events > 100 * len(wave.bursts)


def test_energy_results_unchanged():
    a = aetools.analyze(SAMPLES / "synthetic.csv", fits=False, lyapunov=False, classify=False)
    ref = pd.read_csv(SAMPLES / "synthetic_events.csv")
    ref = ref[ref["partial"].isna()]
    assert a.signal_kind["kind"] == "energy" and a.hits is None
    np.testing.assert_array_equal(a.events["i_max"], ref["i_max"])


def test_analyze_bad_combinations(wave):
    with pytest.raises(ParameterError, match="envelope applies to a waveform"):
        aetools.analyze(SAMPLES / "synthetic.csv", envelope=1e-3, fits=False, lyapunov=False)
    with pytest.raises(ParameterError, match="no sampling rate"):
        aetools.analyze(wave.values, fits=False, lyapunov=False)


def _sample_generator():
    """``data/samples/make_synthetic_ae.py`` as a module (its ``PARAMS`` made the sample)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "make_synthetic_ae", SAMPLES / "make_synthetic_ae.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_bundled_sample_matches_its_truth():
    """The bundled recording is its generator's output, each burst is one hit at the default
    settings (6 x noise RMS, metals timing), and its catalogue statistics are determinable and
    recover the generator's laws (b = 1, energy exponent 1.5, amplitude exponent 1 + b = 2).

    Tolerances: the first crossing is at most 3 samples (3 us, under half a 150 kHz period)
    after the onset and the AIC pick within 3 us of it; a hit's peak differs from the clean
    burst's sampled peak by at most the largest noise sample in the hit (< 5 noise RMS for the
    ~5e4 samples of all hits); the hit energy from the clean burst's energy over the hit's
    samples by the noise terms (< 4 of their SD); exponents within 3 SE of the truth."""
    import scipy.io.wavfile

    from aetools.hits.catalogue import catalogue_statistics

    gen = synthetic_ae(**_sample_generator().PARAMS)
    fs, x = scipy.io.wavfile.read(WAVE)
    assert fs == gen.fs and x.dtype == np.float32
    np.testing.assert_array_equal(x, gen.values.astype(np.float32))
    truth = pd.read_csv(SAMPLES / "synthetic_ae_bursts.csv")
    pd.testing.assert_frame_equal(truth, gen.bursts, check_exact=False, rtol=1e-8)

    h = detect_hits(WAVE)
    noise = h.attrs["noise_rms"]
    assert noise == pytest.approx(gen.params["noise_rms"], rel=0.03)
    assert len(h) == len(truth) >= 150
    lag = h["time"].to_numpy() - truth["onset"].to_numpy()
    assert np.all((lag >= 0) & (lag <= 3e-6))
    assert np.all(np.abs(h["time_aic"] - truth["onset"]) <= 3e-6)
    assert np.all(np.abs(h["amplitude"] - truth["peak"]) < 5 * noise)
    clean = gen.features(h["threshold"].iat[0])
    assert len(clean) == len(h)
    assert np.all(np.abs(h["i_first"] - clean["i_first"]) <= 1)
    # Energy over the hit's own samples: clean burst plus noise, sum (u + n)^2 dt, so the
    # deviation from sum u^2 dt is N sigma^2 dt on average with the SD of 2 sum(u n) + sum n^2.
    sigma, dt = gen.params["noise_rms"], 1.0 / gen.fs
    z = []
    for k in range(len(h)):
        i0, u = gen.clean_burst(k)
        a, b = int(h["i_first"].iat[k]) - i0, int(h["i_last"].iat[k]) - i0
        seg = np.zeros(b - a + 1)
        lo, hi = max(a, 0), min(b + 1, u.size)
        seg[lo - a : hi - a] = u[lo:hi]
        e_clean = np.sum(seg**2) * dt / 1e-14
        mean = seg.size * sigma**2 * dt / 1e-14
        sd = np.hypot(2 * sigma * np.sqrt(np.sum(seg**2)), np.sqrt(2 * seg.size) * sigma**2)
        z.append((h["energy"].iat[k] - e_clean - mean) / (sd * dt / 1e-14))
    assert np.max(np.abs(z)) < 4.0 and abs(np.mean(z)) < 4.0 / np.sqrt(len(z))

    st = catalogue_statistics(h)
    b = st.b_value
    assert isinstance(b["b"], float) and 0 < b["stderr_shi_bolt"] < 0.15
    assert abs(b["b"] - 1.0) < 3 * b["stderr_shi_bolt"]
    for q, alpha in (("energy", 1.5), ("amplitude", 2.0)):
        f = st.distributions[q].fit
        assert isinstance(f, dict), f
        assert abs(f["alpha"] - alpha) < 3 * f["stderr"], (q, f["alpha"], f["stderr"])
    # 174 hits are 1.7 independent windows of 100: no time series of Ib (issue 23)
    assert st.improved_b["ib"].startswith("not determinable: 174 hits hold 1.7 independent")
    rows = st.waiting_times["thresholds"]
    assert sum(isinstance(r["rate"], float) for r in rows) >= 2, rows
    # the bursts come every 2-3 ms: less than a decade of waiting times, no density
    assert all(isinstance(r["raw"], str) and "decades" in r["raw"] for r in rows), rows
    assert st.afra["n"] == len(h)
    assert st.afra["n_tensile"].startswith("not determinable: no boundary given")


def test_cli_hits_and_analyze(tmp_path):
    r = CliRunner()
    out = tmp_path / "h.parquet"
    res = r.invoke(main, ["hits", str(WAVE), "--threshold", "45", "--out", str(out)])
    assert res.exit_code == 0, res.output
    truth = pd.read_csv(SAMPLES / "synthetic_ae_bursts.csv")
    assert f"{len(truth)} above 45.0 dB_AE" in res.output
    table = pd.read_parquet(out)
    assert len(table) == len(truth)
    assert np.all(np.abs(table["time_aic"] - truth["onset"]) < 5e-6)
    csv = tmp_path / "h.csv"
    res = r.invoke(main, ["hits", str(WAVE), "--threshold", "178uV", "-o", str(csv), "-q"])
    assert res.exit_code == 0 and len(pd.read_csv(csv)) == len(truth)
    res = r.invoke(main, ["analyze", str(WAVE), "--no-lle", "--no-fits", "--envelope", "200us"])
    assert res.exit_code == 0, res.output
    # said once: in the summary's "input:" line (it was also echoed to stderr before)
    assert res.output.count("signed, zero-mean oscillating waveform") == 1, res.output
    assert "  kind        : a signed, zero-mean" in res.output
    assert "windows of 200 us" in res.output
    res = r.invoke(main, ["analyze", str(WAVE), "--no-lle", "--no-fits", "-q"])
    assert res.exit_code == 0, res.output
    # no summary: the notice alone, on stderr
    assert res.stdout == "" and res.stderr.count("signed, zero-mean oscillating waveform") == 1


def test_cli_no_hits_is_an_answer(tmp_path):
    out = tmp_path / "none.csv"
    res = CliRunner().invoke(main, ["hits", str(WAVE), "--threshold", "110", "-o", str(out)])
    assert res.exit_code == 0
    assert "no hits above 110.0 dB_AE (noise RMS 2" in res.output
    assert not out.exists()


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (["--hlt", "-5us"], "HLT must be"),
        (["--pdt", "700us", "--hdt", "600us"], "PDT (700 us) must not exceed HDT"),
        (["--threshold", "20"], "below the noise floor"),
        (["--hdt", "800"], "with its unit"),
        (["--threshold", "loud"], "--threshold"),
    ],
)
def test_cli_bad_input(args, match):
    res = CliRunner().invoke(main, ["hits", str(WAVE), *args])
    assert res.exit_code == 2
    assert match in res.output and "Traceback" not in res.output
    assert len(res.output.strip().splitlines()) == 1


def _tradb(path: Path, x: np.ndarray, fs: int, rec: int) -> None:
    from vallenae.io import TraDatabase, TraRecord

    TraDatabase.create(str(path))
    with sqlite3.connect(path) as con:
        con.execute("INSERT INTO tr_params VALUES (1, 1, 1, 1.0, 0.01)")
    with TraDatabase(str(path), mode="rw") as db:
        for k, s in enumerate(range(0, x.size, rec)):
            db.write(
                TraRecord(
                    time=s / fs,
                    channel=1,
                    param_id=1,
                    pretrigger=0,
                    threshold=1e-4,
                    samplerate=fs,
                    samples=len(x[s : s + rec]),
                    data=x[s : s + rec].astype(np.float32),
                    trai=k + 1,
                )
            )


def test_tradb_roundtrip(tmp_path, wave):
    pytest.importorskip("vallenae")
    p = tmp_path / "rec.tradb"
    _tradb(p, wave.values, int(wave.fs), 8192)
    from aetools.io import load_signal

    sig = load_signal(p)
    assert sig.fs == wave.fs and sig.source["format"] == "tradb"
    # 10 uV quantisation of the blob (TR_mV = 0.01): the same hits.
    np.testing.assert_allclose(sig.values, wave.values, atol=6e-6)
    a = detect_hits(sig, threshold_db=45.0)
    b = detect_hits(wave.values, fs=wave.fs, threshold_db=45.0)
    np.testing.assert_array_equal(a["i_first"], b["i_first"])


def test_pridb_hits(tmp_path):
    vae = pytest.importorskip("vallenae")
    p = tmp_path / "rec.pridb"
    vae.io.PriDatabase.create(str(p))
    with sqlite3.connect(p) as con:
        con.execute("INSERT INTO ae_params VALUES (1, 1, 1, 1.0, 1.0, 1.0)")
    with vae.io.PriDatabase(str(p), mode="rw") as db:
        for k in range(3):
            db.write_hit(
                vae.io.HitRecord(
                    time=0.1 * (k + 1),
                    channel=1,
                    param_id=1,
                    amplitude=1e-3 * (k + 1),
                    duration=200e-6,
                    energy=1000.0 * (k + 1),
                    rms=2e-5,
                    threshold=1e-4,
                    rise_time=20e-6,
                    signal_strength=50.0,
                    counts=30,
                    trai=k + 1,
                )
            )
    from aetools.io.vallen import load_pridb_hits

    h = load_pridb_hits(p)
    assert h["amplitude_db"].tolist() == pytest.approx([60.0, 66.0206, 69.5424], abs=1e-3)
    assert h["average_frequency"].tolist() == pytest.approx([150e3] * 3)
    assert h["energy_aj"].tolist() == pytest.approx([1000.0, 2000.0, 3000.0])
    res = CliRunner().invoke(main, ["hits", str(p)])
    assert res.exit_code == 0 and "3 hits read" in res.output


def test_missing_vallenae_is_one_line(tmp_path, monkeypatch):
    p = tmp_path / "x.tradb"
    p.write_bytes(b"")
    monkeypatch.setitem(sys.modules, "vallenae", None)
    with pytest.raises(MissingDependencyError, match=r"pip install 'aetools\[vallen\]'"):
        from aetools.io.vallen import load_tradb

        load_tradb(p)
    res = CliRunner().invoke(main, ["hits", str(p)])
    assert res.exit_code == 2 and "aetools[vallen]" in res.output


def test_hits_json_and_plot_use_the_catalogue(tmp_path):
    pytest.importorskip("aetools.hits.catalogue")
    res = CliRunner().invoke(
        main,
        ["hits", str(WAVE), "--json", str(tmp_path / "h.json"), "--plot", str(tmp_path / "h.png")],
    )
    assert res.exit_code == 0, res.output
    doc = json.loads((tmp_path / "h.json").read_text())
    assert doc["hits"]["count"] == len(pd.read_csv(SAMPLES / "synthetic_ae_bursts.csv"))
    assert isinstance(doc["catalogue"]["b_value"]["b"], float)
    assert (tmp_path / "h.png").stat().st_size > 0 and (tmp_path / "h.pdf").exists()


def test_signal_input_keeps_its_channel():
    x = synthetic_ae(0.02, seed=1).values
    s = Signal(x, dt=1 / 2e6, source={"channel": 3, "time_unit": "s"})
    assert set(detect_hits(s, threshold_db=45.0)["channel"]) == {3}


@pytest.mark.parametrize(
    "x",
    [
        np.random.default_rng(0).normal(size=100_000).astype(np.float32),
        (np.random.default_rng(1).normal(size=50_001) * 3).astype(np.int16),  # many exact zeros
        np.abs(np.random.default_rng(2).standard_cauchy(30_000)),
        np.random.default_rng(3).integers(0, 255, 5000).astype(np.uint8),
        np.array([-1.0, 0.0, 0.0, 2.0, -3.0]),
    ],
)
def test_kind_statistics_equal_numpy_s(x):
    """The one-pass kernel of signal_kind (no float64 copy, no branches) against the numpy
    definitions: the negative fraction of the non-zero samples, |mean| / RMS, and the sign
    changes between consecutive non-zero samples per non-zero sample."""
    from aetools.hits.kind import signal_kind

    v = np.asarray(x, dtype=np.float64)
    rms = np.sqrt(np.mean(v * v))
    sg = np.sign(v)
    sg = sg[sg != 0]
    k = signal_kind(x)
    assert k.negative_fraction == np.count_nonzero(v < 0) / np.count_nonzero(v)
    assert k.mean_over_rms == pytest.approx(abs(v.mean()) / rms, rel=1e-12)
    assert k.crossing_rate == np.count_nonzero(sg[1:] != sg[:-1]) / (sg.size - 1)


def test_a_given_threshold_on_a_wav_has_no_acquisition_line():
    """Only a .tradb has acquisition settings: a threshold given for a WAV is just the
    threshold (the first version of the .tradb path said "threshold as given" under every
    waveform's hits)."""
    from aetools.report import header_lines

    sample = Path(__file__).resolve().parents[1] / "data" / "samples" / "synthetic_ae.wav"
    r = aetools.analyze(sample, threshold_db=45.0, fits=False, lyapunov=False, classify=False)
    assert r.hits.attrs["settings"]["threshold_db"] == pytest.approx(45.0)
    assert "acquisition" not in r.hits.attrs
    assert "threshold as given" not in "\n".join(header_lines(r))

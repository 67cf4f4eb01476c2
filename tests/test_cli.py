"""The command line: summaries, JSON, and one-line errors with exit code 2."""
import json
import subprocess
import sys

import pytest

BASE = ["--mass", "80", "--stiffness", "10000", "--leg-length", "0.9", "--hip-width", "0.45"]


def run(*args):
    return subprocess.run([sys.executable, "-m", "frontal", *args], capture_output=True,
                          text=True, timeout=300)


def test_orbit_json_reports_the_cycle():
    r = run("orbit", "--model", "fixed-hip", *BASE, "--omega", "20", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["status"] == 0 and d["stable"] is True
    assert 0 < d["max_multiplier"] < 1
    assert len(d["multipliers"]) == 5


def test_min_frequency_summary_shows_prediction():
    r = run("min-frequency", "--model", "fixed-ankle", *BASE)
    assert r.returncode == 0, r.stderr
    assert "omega_s,min (computed)" in r.stdout
    assert "omega_n + omega_p" in r.stdout and "14.432" in r.stdout
    assert "search resolves" in r.stdout and "bands and gaps from 0.04 rad/s" in r.stdout


def test_min_frequency_reports_coarse_steps_and_refines_them():
    r = run("min-frequency", "--model", "fixed-hip", *BASE)
    assert r.returncode == 0, r.stderr
    assert "coarser than the branch's curves" in r.stdout
    d = json.loads(run("min-frequency", "--model", "fixed-hip", *BASE, "--refine", "--json").stdout)
    assert d["coarse_steps"] == []
    assert abs(d["omega_min"] - 15.45) < 0.02


@pytest.mark.parametrize("args,word", [
    (["orbit", "--model", "fixed-hip", "--mass", "-80", "--stiffness", "10000",
      "--leg-length", "0.9", "--hip-width", "0.45", "--omega", "20"], "mass"),
    (["orbit", "--model", "knee", *BASE, "--omega", "20"], "model"),
    (["orbit", *BASE], "--omega"),
    (["orbit", *BASE, "--omega", "zero"], "--omega"),
    (["min-frequency", "--swing-fraction", "0.7", *BASE], "swing_fraction"),
])
def test_bad_input_is_one_line_and_exit_2(args, word):
    r = run(*args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0]
    assert "Traceback" not in r.stderr


"""A job runs no case twice (ccpj/run_index.py): a finished run entered under its configuration is copied into
another folder that asks for the same configuration, and nothing else is."""
from __future__ import annotations

import json

import pytest

from ccpj import config as C
from ccpj import run_index


def _finished(folder, cfg, status="ok", model_version=C.MODEL_VERSION):
    folder.mkdir(parents=True)
    (folder / "curve.csv").write_text("displacement_mm,force_N\n0,0\n1,1\n")
    (folder / "metrics.json").write_text("{}\n")
    (folder / "vtk").mkdir()
    (folder / "vtk" / "beam.0.vtu").write_text("x")
    (folder / "run.json").write_text(json.dumps({"status": status, "config_hash": C.config_hash(cfg),
                                                 "model_version": model_version}))


def test_a_finished_run_is_read_by_another_folder_of_the_same_configuration(tmp_path, monkeypatch):
    monkeypatch.setenv(run_index.ENV, str(tmp_path / "index"))
    cfg = C.load(None, ["bead.cone_angle_deg=40"])
    _finished(tmp_path / "bending_a40", cfg)
    run_index.enter(tmp_path / "bending_a40", cfg)
    src = run_index.reuse(tmp_path / "table_s2" / "mu0.15", cfg)
    assert src == (tmp_path / "bending_a40").resolve()
    got = tmp_path / "table_s2" / "mu0.15"
    assert run_index.is_done(got, cfg)
    assert (got / "vtk" / "beam.0.vtu").is_file() and (got / "metrics.json").is_file()
    assert (got / run_index.REUSED_NOTE).read_text().strip() == str(src)
    assert not list(got.glob(".*.tmp"))


def test_another_configuration_a_failed_run_or_an_older_model_is_not_read(tmp_path, monkeypatch):
    monkeypatch.setenv(run_index.ENV, str(tmp_path / "index"))
    cfg = C.load(None, ["bead.cone_angle_deg=40"])
    other = C.load(None, ["bead.cone_angle_deg=90"])
    _finished(tmp_path / "a40", cfg)
    run_index.enter(tmp_path / "a40", cfg)
    assert run_index.reuse(tmp_path / "b", other) is None
    _finished(tmp_path / "old", other, model_version=C.MODEL_VERSION - 1)
    run_index.enter(tmp_path / "old", other)            # not done at this model version: not entered
    assert run_index.reuse(tmp_path / "c", other) is None
    _finished(tmp_path / "bad", other, status="failed")
    run_index.enter(tmp_path / "bad", other)
    assert run_index.reuse(tmp_path / "d", other) is None


def test_without_the_index_nothing_is_entered_or_read(tmp_path, monkeypatch):
    monkeypatch.delenv(run_index.ENV, raising=False)
    cfg = C.load(None, [])
    _finished(tmp_path / "a", cfg)
    run_index.enter(tmp_path / "a", cfg)
    assert run_index.reuse(tmp_path / "b", cfg) is None
    assert not (tmp_path / "index").exists()


def test_a_run_entered_and_then_removed_is_run_again(tmp_path, monkeypatch):
    monkeypatch.setenv(run_index.ENV, str(tmp_path / "index"))
    cfg = C.load(None, [])
    _finished(tmp_path / "a", cfg)
    run_index.enter(tmp_path / "a", cfg)
    (tmp_path / "a" / "curve.csv").unlink()
    assert run_index.reuse(tmp_path / "b", cfg) is None


def test_complete_says_done_here_read_from_elsewhere_or_to_run(tmp_path, monkeypatch):
    monkeypatch.setenv(run_index.ENV, str(tmp_path / "index"))
    cfg = C.load(None, [])
    _finished(tmp_path / "a", cfg)
    assert run_index.complete(tmp_path / "a", cfg) == (True, None)          # and it is entered on the way
    assert run_index.complete(tmp_path / "b", cfg) == (True, (tmp_path / "a").resolve())
    assert run_index.complete(tmp_path / "c", C.load(None, ["bead.cone_angle_deg=90"])) == (False, None)

"""Output paths are checked before anything is computed, and an output folder holds only this run's figures."""


import pytest

from aerostate.cli import main


def _boom(*a, **k):
    raise AssertionError("computed before the output path was checked")


@pytest.mark.parametrize("argv", [
    ["flutter", "--wing", "goland", "--plot", "{tmp}"],                     # a directory given as a file
    ["flutter", "--wing", "goland", "--plot", "{tmp}/missing/vg.png"],      # a missing folder
    ["flutter", "--wing", "goland", "--plot", "{tmp}/vg.txt"],              # an extension matplotlib cannot mean
    ["simulate", "--speed", "120", "--out", "{tmp}/x.png"],                 # CSV text over a PNG name
    ["simulate", "--speed", "120", "--out", "{tmp}/sim.csv", "--plot", "{tmp}/nope/sim.png"],
    ["statespace", "--wing", "goland", "--speed", "100", "--out", "{tmp}/model.txt"],
    ["rate-limits", "--speeds", "100", "--plot", "{tmp}/env.jpg"],
    ["study", "--out", "{tmp}/afile"],                                       # an existing file as the folder
    ["report", "--out", "{tmp}/afile"],
])
def test_bad_output_paths_fail_before_computing(argv, tmp_path, capsys, monkeypatch):
    (tmp_path / "afile").write_text("keep me")
    monkeypatch.setattr("aerostate.cli.commands.build_model", _boom)
    monkeypatch.setattr("aerostate.cli.commands.wing_from_args", _boom)
    monkeypatch.setattr("aerostate.cli.commands._family", _boom)
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not allowed" in err
    assert (tmp_path / "afile").read_text() == "keep me"
    assert not list(tmp_path.glob("*.png")) and not (tmp_path / "x.png").exists()


def test_an_output_folder_is_created_and_stale_figures_are_removed(tmp_path, capsys):
    from aerostate.report.outputs import write_study_outputs
    from aerostate.studies.frozen import StudyConfig, run_study

    out = tmp_path / "new" / "study"
    cfg = StudyConfig(spans=(6.111,), rates=(0.0, 1.0), outboard_ea=(0.33,), spring_gj=(1.0,), elements=(4, 2))
    res = run_study(out, cfg, workers=1, progress=False)
    stale = out / "study_span_7.605.png"
    stale.write_bytes(b"old figure of another configuration")
    paths = write_study_outputs(res, out)
    assert (out / "study_span_6.111.png") in paths and not stale.exists()
    assert (out / "summary.md").exists()


def test_results_are_printed_before_figures(tmp_path, capsys, monkeypatch):
    """A figure that fails after the solving must not lose the results: they are printed first."""
    def fail(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr("aerostate.report.plots.plot_vg", fail)
    rc = main(["flutter", "--wing", "goland", "--elements", "8", "--json", "--plot", str(tmp_path / "vg.png")])
    out = capsys.readouterr()
    assert '"flutter_speed"' in out.out          # the result reached stdout before the figure failed
    assert rc == 2 and out.err.count("\n") == 1   # the failure itself: one line
    assert "disk full" in out.err

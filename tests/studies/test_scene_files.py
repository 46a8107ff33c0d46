"""Every scene of `fem-granular reproduce` writes exactly the files its report section links:
the checker on synthetic sections, fake scenes through reproduce (a stray file, a dangling
link, declared helper outputs, the shared cache), and real cheap scenes into a fresh
directory, where the written set must equal the linked set."""

from pathlib import Path

import pytest

from fem_granular.studies import report as reproduce
from fem_granular.core import SolverError
from fem_granular.patterns import have_renderer

pytestmark = pytest.mark.contract


# ---- the checker on synthetic sections -----------------------------------------------------
SECTION = """## Figure 99: something

![fig99](fig99_a.png) ![b](fig99_b.png "a title")

Data: `fig99_a.csv`; ParaView: `fig99_mesh.xdmf` (+ .h5). See [the paper](https://example.org/p.pdf),
[below](#figure-100) and `fem_granular/spectrum.py`, `fem_granular.core.meshes.graded_nodes`.
Also [the diagram](fig99_dir/diagram.json).
"""


def test_references_are_links_images_and_output_file_code_spans():
    assert reproduce.references(SECTION) == {
        "fig99_a.png", "fig99_b.png", "fig99_a.csv", "fig99_mesh.xdmf", "fig99_dir/diagram.json"}


def test_checker_accepts_exactly_the_linked_files_and_xdmf_side_files():
    wrote = {"fig99_a.png", "fig99_b.png", "fig99_a.csv", "fig99_mesh.xdmf", "fig99_mesh.h5",
             "fig99_dir/diagram.json"}
    assert reproduce.check_scene_files(SECTION, wrote) is None
    # The .h5 side file is allowed, not required.
    assert reproduce.check_scene_files(SECTION, wrote - {"fig99_mesh.h5"}) is None


def test_checker_names_stray_and_dangling_files_in_one_line():
    wrote = {"fig99_a.png", "fig99_a.csv", "fig99_mesh.xdmf", "fig99_dir/diagram.json",
             "fig99_dir/fig08.png", "stray.csv"}
    reason = reproduce.check_scene_files(SECTION, wrote)
    assert reason is not None and "\n" not in reason
    assert "written but not linked: fig99_dir/fig08.png, stray.csv" in reason
    assert "linked but not written by this run: fig99_b.png" in reason


def test_declared_helper_outputs_are_allowed_but_not_required():
    wrote = {"fig99_a.png", "fig99_b.png", "fig99_a.csv", "fig99_mesh.xdmf",
             "fig99_dir/diagram.json", "fig99_dir/work.json"}
    assert "fig99_dir/work.json" in reproduce.check_scene_files(SECTION, wrote)
    assert reproduce.check_scene_files(SECTION, wrote, helpers=("fig99_dir/*",)) is None
    assert reproduce.check_scene_files(SECTION, wrote - {"fig99_dir/work.json"},
                                       helpers=("fig99_dir/*",)) is None


def test_listing_skips_the_shared_cache_and_sees_rewrites(tmp_path):
    (tmp_path / "cache" / "point").mkdir(parents=True)
    (tmp_path / "cache" / "point" / "x.json").write_text("{}")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "a.csv").write_text("1")
    (tmp_path / "b.png").write_text("2")
    before = reproduce.listing(tmp_path)
    assert set(before) == {"sub/a.csv", "b.png"}
    (tmp_path / "b.png").write_text("22")
    (tmp_path / "c.csv").write_text("3")
    assert reproduce.written(before, reproduce.listing(tmp_path)) == {"b.png", "c.csv"}


# ---- fake scenes through reproduce -----------------------------------------------------------
FAKE = {
    "fig90_ok": ('HELPER_OUTPUTS = ("fig90_work/*",)  # a resumable work directory\n',
                 ["fig90.png", "fig90_work/state.json", "cache/point/k.json"],
                 "## Figure 90\n\n![fig90](fig90.png)\n"),
    "fig91_stray": ("", ["fig91.png", "fig91_extra.csv"], "## Figure 91\n\n![fig91](fig91.png)\n"),
    "fig92_dangling": ("", ["fig92.png"],
                       "## Figure 92\n\n![fig92](fig92.png) Data: `fig92.csv`.\n"),
}


def _write_fake_demos(demos: Path):
    for name, (header, files, section) in FAKE.items():
        body = [header, "from pathlib import Path", "", "def scene(out, session, quick=False):"]
        for f in files:
            body += [f"    Path(out, {f!r}).parent.mkdir(parents=True, exist_ok=True)",
                     f"    Path(out, {f!r}).write_text('x')"]
        body.append(f"    return {section!r}")
        (demos / f"{name}.py").write_text("\n".join(body) + "\n")


def test_reproduce_fails_a_scene_whose_files_do_not_match_its_links(tmp_path, monkeypatch):
    demos = tmp_path / "demos"
    demos.mkdir()
    _write_fake_demos(demos)
    monkeypatch.setenv("FEM_GRANULAR_SCENES", str(demos))
    out = tmp_path / "out"
    with pytest.raises(SolverError) as exc:
        reproduce.reproduce(out)
    assert "2 scene(s) failed" in str(exc.value)
    report = (out / "report.md").read_text()
    sections = {s.split("\n", 1)[0]: s for s in report.split("\n## ")[1:]}
    assert "FAILED" not in sections["Figure 90"]
    assert ("**FAILED**: scene files do not match the report's links (written but not linked: "
            "fig91_extra.csv)") in sections["Figure 91"]
    assert "linked but not written by this run: fig92.csv" in sections["Figure 92"]
    # The computed text of a failed scene is kept under the FAILED line.
    assert "![fig91](fig91.png)" in sections["Figure 91"]


# ---- real scenes ---------------------------------------------------------------------------
def _sections(report: str) -> list[str]:
    return ["## " + s for s in report.split("\n## ")[1:]]


@pytest.mark.parametrize("only", [
    "fig15_,fig18_",
    pytest.param("fig25_,fig22_", marks=pytest.mark.skipif(
        not have_renderer(), reason="pyvista/VTK or EGL missing: the pattern images are skipped")),
])
@pytest.mark.slow
def test_real_scenes_write_exactly_what_they_link(tmp_path, only):
    out = tmp_path / "results"
    reproduce.reproduce(out, only=only)     # raises if any scene fails, the file check included
    files = set(reproduce.listing(out)) - {"report.md"}
    refs = set()
    for section in _sections((out / "report.md").read_text()):
        assert "FAILED" not in section
        refs |= reproduce.references(section)
    side = {r[:-len(".xdmf")] + ".h5" for r in refs if r.endswith(".xdmf")}
    assert refs <= files
    assert files - refs <= side

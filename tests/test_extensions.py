"""The table of candidate extensions: checked against the tables, applied only through table values."""

import json

import pytest

from post import config, extensions, heap, measured
from post.diagnosis_study import Setting, prepare
from post.tables import TableError
from tests.conftest import ROOT, copy_project

E = {"sand": 0.703, "rubber": 0.30}


@pytest.fixture(scope="module")
def tables():
    return config.load_tables(ROOT, "smoke")


@pytest.fixture(scope="module")
def exts(tables):
    return extensions.load_extensions(tables, ROOT)


def test_the_table_names_every_candidate_of_the_catalogue(exts):
    assert set(exts) == set(measured.CANDIDATES)


def test_polydispersity_span_keeps_the_mean_and_reaches_the_sieve(tables):
    sizes = tables["repose"]["heap"]["particle_diameters"]
    out = extensions.stretched(sizes, 2.0)
    assert sum(out) / len(out) == pytest.approx(sum(sizes) / len(sizes))
    assert max(out) / min(out) == pytest.approx(2.0)
    assert extensions.stretched(sizes, extensions.span_of(sizes)) == pytest.approx(sizes)
    with pytest.raises(ValueError, match="at least 1"):
        extensions.stretched(sizes, 0.9)
    assert min(extensions.stretched([1.0, 3.0], 1e9)) > 0


def _context(tables, composition, **kw):
    rep = tables["repose"]
    case = {"id": "x", "composition": composition}
    return heap.heap_context(case, rep["heap"], rep["funnel"], tables["materials"], E, 500, 0, **kw)


@pytest.mark.parametrize("name", sorted(measured.CANDIDATES))
def test_every_candidate_at_its_baseline_renders_the_studies_decks(tables, exts, name, tmp_path):
    ext = exts[name]
    changed = extensions.apply(tables, ext, ext.baseline)
    for setting in (Setting("heap", rubber_fraction=0.5), Setting("drop", material="rubber", drop_height_mm=340.0)):
        assert prepare(changed, E, setting, 1, tmp_path).key == prepare(tables, E, setting, 1, tmp_path).key


def test_the_settings_a_candidate_leaves_unchanged_are_told_by_their_decks(tables, exts, tmp_path):
    """`unchanged_settings` compares rendered decks: the size ratio scales the rubber only, so the
    sand heap and both drops keep their decks at every design point, and a mixture heap does not;
    the particle-particle restitution changes every heap and neither drop."""
    from post import diagnosis
    from post.diagnosis_study import unchanged_settings

    sand, mix, rubber = (Setting("heap", rubber_fraction=f) for f in (0.0, 0.5, 1.0))
    drops = [Setting("drop", material=m, drop_height_mm=340.0) for m in ("sand", "rubber")]
    everything = [sand, mix, rubber, *drops]

    def unchanged(name):
        ext = exts[name]
        design = diagnosis.design_points(ext.low, ext.high, 4, include=ext.baseline)
        return unchanged_settings(tables, E, ext, design, everything, 0, tmp_path)

    assert unchanged("size_ratio") == {sand, *drops}
    assert unchanged("pp_restitution") == set(drops)
    assert unchanged("speed_dependent_restitution") == set()


@pytest.mark.parametrize("name", sorted(measured.CANDIDATES))
def test_every_candidate_away_from_its_baseline_changes_a_mixture_heap(tables, exts, name, tmp_path):
    ext = exts[name]
    mix = Setting("heap", rubber_fraction=0.5)
    assert prepare(extensions.apply(tables, ext, ext.high), E, mix, 1, tmp_path).key != \
        prepare(tables, E, mix, 1, tmp_path).key


def test_what_each_candidate_changes_in_the_deck(tables, exts):
    base = _context(tables, {"sand": 0.5, "rubber": 0.5})
    # size ratio: the rubber templates' radii scale, the sand's do not
    t = extensions.apply(tables, exts["size_ratio"], 1.5)
    ctx = _context(t, {"sand": 0.5, "rubber": 0.5}, diameter_scale={"rubber": t["model_features"]["rubber_diameter_scale"]})
    radii = {m: sorted(x["radius"] for x in ctx["templates"] if x["material"] == m) for m in ("sand", "rubber")}
    base_radii = sorted(x["radius"] for x in base["templates"] if x["material"] == "sand")
    assert radii["sand"] == pytest.approx(base_radii)
    assert radii["rubber"] == pytest.approx([1.5 * r for r in base_radii])
    # equal volume fractions: fewer, larger rubber particles (number weight / 1.5**3)
    w = {m: sum(x["weight"] for x in ctx["templates"] if x["material"] == m) for m in ("sand", "rubber")}
    assert w["rubber"] / w["sand"] == pytest.approx(1.5**-3)
    # particle-particle restitution: particle pairs scaled, particle-wall pairs kept
    ctx = _context(tables, {"sand": 0.5, "rubber": 0.5}, particle_restitution_factor=0.5)
    e0, e1 = base["props"]["per_pair"]["coefficientRestitution"], ctx["props"]["per_pair"]["coefficientRestitution"]
    n = 3   # sand, rubber, wall: row-major 3 x 3
    for i in range(n):
        for j in range(n):
            expected = e0[i * n + j] * (1.0 if 2 in (i, j) else 0.5)
            assert e1[i * n + j] == pytest.approx(expected)
    # cross friction: the sand-rubber entry only
    t = extensions.apply(tables, exts["cross_friction"], 0.2)
    f0 = base["props"]["per_pair"]["coefficientFriction"]
    f1 = _context(t, {"sand": 0.5, "rubber": 0.5})["props"]["per_pair"]["coefficientFriction"]
    assert [i for i in range(9) if f0[i] != f1[i]] == [1, 3] and f1[1] == 0.2
    # cohesion: the SJKR model switched on, and its energy density in the deck
    t = extensions.apply(tables, exts["cohesion"], 5000.0)
    ctx = _context(t, {"sand": 1.0})
    assert ctx["contact"]["cohesion"] == "sjkr"
    assert ctx["props"]["per_pair"]["cohesionEnergyDensity"] == [5000.0] * 4


def test_speed_dependent_restitution_acts_on_a_drop_at_another_height_only(tables, exts, tmp_path):
    t = extensions.apply(tables, exts["speed_dependent_restitution"], 0.2)
    at = lambda tab, h, seed: prepare(tab, E, Setting("drop", material="sand", drop_height_mm=h), seed, tmp_path)
    cal = at(t, 340.0, 0).payload["e"] / E["sand"]
    low = at(t, 85.0, 0).payload["e"] / E["sand"]
    assert cal == pytest.approx(1.0, abs=0.002)   # the calibration drop (its release height jittered by 1 mm)
    v_ratio = ((at(t, 85.0, 0).payload["drop"]["drop_height"] - 0.005) / (0.340 - 0.005)) ** 0.5
    assert low == pytest.approx(v_ratio**-0.2)
    # seeds draw different release heights; a seed's drop is reproducible
    assert at(tables, 340.0, 0).key == at(tables, 340.0, 0).key != at(tables, 340.0, 1).key


def _write_extensions(tmp_path, edit):
    import yaml

    root = copy_project(tmp_path)
    path = root / "decks" / "extensions.yaml"
    table = yaml.safe_load(path.read_text())
    edit(table["candidates"])
    path.write_text(yaml.safe_dump(table))
    return root


BAD = {
    "unknown candidate": (lambda c: c.update(moisture=dict(c["cohesion"])), ["'moisture'", "unknown candidate"]),
    "baseline not the tables'": (lambda c: c["rubber_density"].update(baseline=1200.0),
                                 ["'rubber_density'", "field 'baseline'", "not the tables' value 1300"]),
    "range not increasing": (lambda c: c["cross_friction"].update(range=[0.9, 0.1]),
                             ["'cross_friction'", "field 'range'", "not increasing"]),
    "range outside the physics": (lambda c: c["polydispersity"].update(range=[0.5, 2.0]),
                                  ["'polydispersity'", "field 'range.0'", "outside"]),
    "baseline outside the range": (lambda c: c["rubber_density"].update(range=[1400.0, 2600.0]),
                                   ["'rubber_density'", "field 'baseline'", "outside the range"]),
    "unknown model feature": (lambda c: c["size_ratio"].update(change={"model": "rubber_scale"}),
                              ["'size_ratio'", "field 'change.model'", "unknown model feature"]),
    "path naming nothing": (lambda c: c["rubber_density"].update(change={"materials": "materials.rubber.densty"}),
                            ["'rubber_density'", "field 'change.materials'", "names no value"]),
    "two kinds of change": (lambda c: c["size_ratio"].update(change={"model": "rubber_diameter_scale",
                                                                     "heap_span": "particle_diameters"}),
                            ["'size_ratio'", "field 'change'", "exactly one"]),
    "quoted number": (lambda c: c["rubber_density"].update(baseline="1300"), ["baseline"]),
}


def test_a_tables_baseline_follows_an_edit_of_the_tables(tmp_path):
    import yaml

    root = copy_project(tmp_path)
    assert yaml.safe_load((root / "decks" / "extensions.yaml").read_text())["candidates"]["rubber_density"]["baseline"] == "tables"
    materials = root / "decks" / "materials.yaml"
    materials.write_text(materials.read_text().replace("density: 1300 ", "density: 1150 "))
    tables = config.load_tables(root, "smoke")
    assert tables["materials"]["materials"]["rubber"]["density"] == 1150
    assert extensions.load_extensions(tables, root)["rubber_density"].baseline == 1150.0


def test_a_model_feature_has_no_tables_baseline(tmp_path):
    root = _write_extensions(tmp_path, lambda c: c["size_ratio"].update(baseline="tables"))
    with pytest.raises(TableError, match="'size_ratio'.*field 'baseline'.*identity"):
        extensions.load_extensions(config.load_tables(root, "smoke"), root)


@pytest.mark.parametrize("case", sorted(BAD))
def test_a_bad_extensions_table_is_rejected_naming_file_candidate_and_field(tmp_path, case):
    edit, words = BAD[case]
    root = _write_extensions(tmp_path, edit)
    tables = config.load_tables(root, "smoke")
    with pytest.raises(TableError) as err:
        extensions.load_extensions(tables, root)
    message = str(err.value)
    assert "decks/extensions.yaml" in message
    for word in words:
        assert word in message, f"{word!r} not in {message!r}"


def test_a_scale_narrows_a_range_inside_the_candidates_and_nowhere_else(tables, exts):
    table_exts = extensions.load_extensions(config.load_tables(ROOT, "default"), ROOT)
    narrowed = tables["scale"]["diagnosis"]["ranges"]
    for name, ext in exts.items():
        whole = table_exts[name]
        if name in narrowed:
            assert (ext.low, ext.high) == tuple(narrowed[name]) != (whole.low, whole.high)
            assert whole.low <= ext.low <= ext.baseline <= ext.high <= whole.high
        else:
            assert (ext.low, ext.high) == (whole.low, whole.high)
        assert ext.baseline == whole.baseline and ext.change == whole.change


@pytest.mark.parametrize("ranges, words", [
    ({"size_ratio": [0.5, 1.6]}, ["size_ratio", "inside the candidate's [0.6, 1.6]"]),
    ({"size_ratio": [1.1, 1.6]}, ["size_ratio", "baseline 1"]),
    ({"size_ratio": [1.6, 1.2]}, ["size_ratio", "not an increasing range"]),
    ({"moisture": [0.0, 1.0]}, ["moisture", "unknown candidate"]),
])
def test_a_bad_scale_range_is_rejected_naming_the_scale_and_candidate(tables, ranges, words):
    bad = {**tables, "scale": {**tables["scale"], "diagnosis": {**tables["scale"]["diagnosis"], "ranges": ranges}}}
    with pytest.raises(TableError) as err:
        extensions.load_extensions(bad, ROOT)
    for word in ["decks/scales/smoke.yaml", "diagnosis.ranges", *words]:
        assert word in str(err.value), word


def _solid_volume(context) -> float:
    """m3 of solid in a heap context: its count times the templates' number-weighted mean volume."""
    import math

    mean = sum(t["weight"] * 4.0 / 3.0 * math.pi * t["radius"] ** 3 for t in context["templates"])
    return context["n_particles"] * mean / sum(t["weight"] for t in context["templates"])


def test_mean_particle_volume_is_the_volume_fraction_harmonic_mean():
    sizes = [1.0e-3, 2.0e-3]
    v_small = 3.14159265358979 / 6.0 * (1.0e-9 + 8.0e-9) / 2.0
    assert heap.mean_particle_volume({"sand": 1.0}, {"sand": sizes}) == pytest.approx(v_small)
    doubled = [2.0 * d for d in sizes]
    # half the volume in particles 8 times larger: 8 of every 9 particles are the small ones
    got = heap.mean_particle_volume({"sand": 0.5, "rubber": 0.5, "glass": 0.0},
                                    {"sand": sizes, "rubber": doubled})
    assert got == pytest.approx(1.0 / (0.5 / v_small + 0.5 / (8.0 * v_small)))
    with pytest.raises(ValueError, match="positive volume fraction"):
        heap.mean_particle_volume({"sand": 0.0}, {"sand": sizes})


@pytest.mark.parametrize("composition", [{"sand": 0.5, "rubber": 0.5}, {"rubber": 1.0}, {"sand": 0.25, "rubber": 0.75}])
def test_a_size_change_keeps_the_heaps_solid_volume_not_its_count(tables, exts, composition):
    """The laboratory pours one funnel load: larger rubber means fewer particles, not a larger heap."""
    base = _context(tables, composition)
    sizes = tables["repose"]["heap"]["particle_diameters"]
    for name, value in (("size_ratio", 1.6), ("size_ratio", 0.6), ("polydispersity", 2.4), ("polydispersity", 1.1)):
        t = extensions.apply(tables, exts[name], value)
        kw = {"diameter_scale": {"rubber": t["model_features"]["rubber_diameter_scale"]}}
        kept = _context(t, composition, solid_volume_of=t["studies_particle_diameters"], **kw)
        counted = _context(t, composition, **kw)
        assert t["studies_particle_diameters"] == sizes
        assert counted["n_particles"] == base["n_particles"] == 500
        one_particle = 4.0 / 3.0 * 3.14159265 * (max(r["radius"] for r in kept["templates"])) ** 3
        assert abs(_solid_volume(kept) - _solid_volume(base)) <= one_particle, (name, value)
        if name == "size_ratio" and value > 1:
            assert kept["n_particles"] < 500 and _solid_volume(counted) > 1.3 * _solid_volume(base)
    # the studies' own sizes: the count is the scale's, exactly
    assert _context(tables, composition, solid_volume_of=sizes)["n_particles"] == 500


def test_the_scale_chooses_what_a_diagnosis_heap_keeps(tables, exts, tmp_path):
    mix = Setting("heap", rubber_fraction=0.5)
    larger = extensions.apply(tables, exts["size_ratio"], 1.4)
    n = tables["scale"]["diagnosis"]["particles"]
    assert tables["scale"]["diagnosis"]["heap_amount"] == "solid_volume"
    assert prepare(larger, E, mix, 1, tmp_path).payload["context"]["n_particles"] < n
    counted = {**larger, "scale": {**larger["scale"], "diagnosis": {**larger["scale"]["diagnosis"],
                                                                    "heap_amount": "particle_count"}}}
    assert prepare(counted, E, mix, 1, tmp_path).payload["context"]["n_particles"] == n
    # a candidate that keeps the sizes keeps the count under either rule
    assert prepare(extensions.apply(tables, exts["pp_restitution"], 0.5), E, mix, 1, tmp_path) \
        .payload["context"]["n_particles"] == n

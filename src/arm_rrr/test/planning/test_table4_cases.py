"""arm_rrr.planning.table4_cases: every row of Table 4, what each fixes and optimises, case 5's orientations."""
import numpy as np

from arm_rrr.planning.table4_cases import CASE5_LATER_ALPHAS_DEG, TABLE4_CASES, TABLE4_PUBLISHED, case5_vertex_alphas


def test_table4_has_every_case():
    expected = {f"{c}{l}" for c in "12" for l in "abcdefgh"} | {"3", "4", "5a", "5b", "5c"}
    assert set(TABLE4_CASES) == expected
    assert TABLE4_CASES["1a"] == ("local_weighted", 0.0, 0.0, ())
    assert TABLE4_CASES["1h"].optimise == ("k", "alpha_1a")
    assert TABLE4_CASES["5c"].alpha_1a_deg == 30.0


def test_case5_vertex_orientations():
    assert np.allclose(case5_vertex_alphas(0.0), np.radians([0.0, 60.0, 45.0, 22.5, 18.0]))


def test_each_row_as_the_source_and_docs_rrr_md_read_it():
    """Cases 1 (W = M) and 2 (W = M²): a k = 0, α_1A = 0°; b–f k = 0 / k optimised at α_1A = 0°, 15°, 30°;
    g α_1A optimised with k = 0; h both optimised. 3 and 4: the five vertex orientations optimised (weighted and
    plain torque norm). 5a-c: the orientations prescribed from α_1A = 0°, 15°, 30°."""
    local = {"a": (0.0, 0.0, ()), "b": (None, 0.0, ("k",)), "c": (0.0, 15.0, ()), "d": (None, 15.0, ("k",)),
             "e": (0.0, 30.0, ()), "f": (None, 30.0, ("k",)), "g": (0.0, None, ("alpha_1a",)),
             "h": (None, None, ("k", "alpha_1a"))}
    for prefix, method in (("1", "local_weighted"), ("2", "local_unweighted")):
        for letter, row in local.items():
            assert TABLE4_CASES[prefix + letter] == (method, *row)
    assert TABLE4_CASES["3"] == ("global_weighted", None, None, ("vertex_alphas",))
    assert TABLE4_CASES["4"] == ("global_unweighted", None, None, ("vertex_alphas",))
    for letter, alpha in zip("abc", (0.0, 15.0, 30.0)):
        assert TABLE4_CASES["5" + letter] == ("nonredundant", None, alpha, ())
    assert list(TABLE4_CASES)[:3] == ["1a", "1b", "1c"] and list(TABLE4_CASES)[-3:] == ["5a", "5b", "5c"]


def test_the_visible_published_rows():
    """Table 4 of the source: E, max|τ1|, max|τ2|, max|τ3| [N m] of the rows it shows."""
    assert TABLE4_PUBLISHED == {"1a": (51.03, 82.63, 32.31, 8.77), "2a": (48.63, 50.33, 30.00, 8.71),
                                "5a": (66.65, 178.82, 28.20, 8.26)}


def test_case_5s_later_vertices():
    assert CASE5_LATER_ALPHAS_DEG == (60.0, 45.0, 22.5, 18.0)
    np.testing.assert_allclose(case5_vertex_alphas(0.25), [0.25, *np.radians([60.0, 45.0, 22.5, 18.0])])

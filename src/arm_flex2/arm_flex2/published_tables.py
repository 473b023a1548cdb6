"""The published results we can see (the dissertation's Table 3: largest signed error over t ∈ [15, 20] s, point case).

Tables 4–7 (rotating) are held out (docs/sources.md): there is nothing to compare them with here.
"""
from arm_flex2.parameters import is_table2_arm

TABLE3 = {
    "pd": {"e1": 0.02022, "e2": 0.000006, "e3": 0.005444, "e4": -0.0000006, "e5": -0.01863,
           "e6": -0.0000006, "e7": -0.002884, "e8": 0.0000006},
    "pd_ff": {"e1": 0.0202, "e2": 0.0000015, "e3": 0.005422, "e4": -0.0000006, "e5": -0.01861,
              "e6": -0.00000015, "e7": -0.002804, "e8": 0.0000006},
    "pid_ff": {"e1": 0.01989, "e2": 0.0000001, "e3": 0.000777, "e4": 0.00000002, "e5": -0.01802,
               "e6": -0.00000009, "e7": -0.00162, "e8": 0.0000001},
}


def published_for(scenario: str, settings: dict) -> dict | None:
    """The published column a run reproduces, when there is one (point case, published gains and model)."""
    if settings.get("reference") != "point" or settings.get("variant") != "published":
        return None
    if settings.get("gains") != "published" or settings.get("m2") != 1.0 or settings.get("L2") != 0.8:
        return None
    if settings.get("feedforward", "published") != "published" or not is_table2_arm(settings):
        return None
    return TABLE3.get(settings.get("controller"))

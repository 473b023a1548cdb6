"""The flex2 model's parameters (Table 2 of the dissertation): declared once for every node that holds the model."""
from arm_common.parameters import Param

# Table 2 of the dissertation: the flex2 model, declared once for every node that holds a model (sim, controllers).
FLEX2_MODEL_PARAMETERS = (
    Param("variant", "str", "published", "flex2 model variant (docs/flex2-model.md)",
          choices=("published", "physical")),
    Param("m1", "float", 1.0, "mass at the end of link 1", "kg", min=1e-6, max=1e3),
    Param("m2", "float", 1.0, "mass at the end of link 2", "kg", min=1e-6, max=1e3),
    Param("L1", "float", 0.8, "length of link 1", "m", min=1e-4, max=10.0),
    Param("L2", "float", 0.8, "length of link 2", "m", min=1e-4, max=10.0),
    Param("k_s", "float", 450.0, "joint stiffness", "N·m/rad", min=0.0, max=1e8),
    Param("b_s", "float", 510.0, "joint damping", "N·m·s/rad", min=0.0, max=1e8),
    Param("k_a", "float", 6.0, "link viscous friction", "N·m·s/rad", min=0.0, max=1e6),
    Param("b_v", "float", 0.02, "motor viscous friction", "N·m·s/rad", min=0.0, max=1e6),
    Param("J", "float", 0.0002, "motor inertia", "kg·m²", min=1e-9, max=1e3),
    Param("k_t", "float", 0.8, "motor torque constant", "N·m/A", min=1e-6, max=1e3),
    Param("g", "float", 9.8, "gravity", "m/s²", min=0.0, max=100.0),
)


def motor_k_t(settings: dict) -> float:
    """The motors' torque constant of a run's settings (the model's default unless set)."""
    return settings.get("k_t", next(p.default for p in FLEX2_MODEL_PARAMETERS if p.name == "k_t"))


PLANT_PREFIX = "plant."   # a `plant.<name>` setting changes the simulated arm only, not the controllers' model


def plant_k_t(settings: dict) -> float:
    """The simulated motors' torque constant: `plant.k_t` when the plant differs from the controllers' model."""
    return float(settings.get(PLANT_PREFIX + "k_t", motor_k_t(settings)))


def is_table2_arm(settings: dict) -> bool:
    """True when the simulated arm is Table 2's (no `plant.<name>` setting moves it off the published values)."""
    defaults = {p.name: p.default for p in FLEX2_MODEL_PARAMETERS}
    return all(float(v) == float(defaults[k[len(PLANT_PREFIX):]]) for k, v in settings.items()
               if k.startswith(PLANT_PREFIX) and k[len(PLANT_PREFIX):] in defaults and k != PLANT_PREFIX + "variant")

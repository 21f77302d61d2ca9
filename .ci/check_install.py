"""smclab installed as a regular package works away from its checkout.

.ci/run calls this with the python of a fresh virtual environment where smclab
was installed with ``pip install CHECKOUT`` (not editable), from a folder
outside the checkout::

    python check_install.py CHECKOUT

It checks that smclab is imported from site-packages, that its tables are the
ones shipped inside the package (every file of CHECKOUT/data, byte for byte),
builds every model with its canonical form, loads every gain table, parameter
table, scenario and erratum, and that ``smclab report`` without the report
extra says what to install.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

import smclab
from smclab import data, gains, models, params

checkout = Path(sys.argv[1]).resolve()
package = Path(smclab.__file__).resolve().parent
assert checkout not in package.parents, f"smclab was imported from the checkout: {package}"
assert checkout not in Path.cwd().resolve().parents and Path.cwd().resolve() != checkout, "run me outside the checkout"
assert "SMCLAB_DATA" not in os.environ, "SMCLAB_DATA would bypass the shipped tables"

folder = data.data_dir()
assert folder == package / "_data", f"tables read from {folder}, not from the installed package"
expected = {p.name: p.read_bytes() for p in (checkout / "data").iterdir() if p.is_file()}
shipped = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
assert shipped == expected, f"shipped {sorted(shipped)}, the checkout has {sorted(expected)}"

plants = [smclab.BallBeam(), smclab.BallBeam(full=True), smclab.BallBeam(friction=True), smclab.Pendulum(),
          smclab.InertiaWheelPendulum(), models.Tora(), smclab.CartPole(), smclab.Integrator(1),
          smclab.Integrator(3)]
classes = {getattr(models, n) for n in models.__all__}
plant_classes = {c for c in classes if isinstance(c, type) and issubclass(c, models.Model) and c is not models.Model}
assert {type(p) for p in plants} == plant_classes, f"a model is not built here: {plant_classes}"
for plant in plants:
    x = np.full(plant.n_states, 0.1)
    xi, phi, gamma = plant.normal_form.evaluate(x)[:3]
    assert np.all(np.isfinite(plant.rhs(0.0, x, 0.0))) and np.isfinite(phi) and gamma != 0, plant
    print(f"{type(plant).__name__:22s} relative degree {plant.normal_form.relative_degree}")

sets = gains.gain_sets()
assert {gs.table for gs in sets} == set(gains.TABLES), "a gain table is missing"
for gs in sets:
    gs.make_law(strict=False)
print(f"{len(sets)} gain sets from tables {', '.join(sorted(gains.TABLES))}")
for cls in (smclab.BallBeamParams, smclab.PendulumParams, smclab.InertiaWheelParams, params.BallBeamFriction,
            params.ToraParams, smclab.CartPoleParams):
    cls.from_table()
energy = data.read_table("table_5_2.csv", required=("law", "energy"), numeric=("energy",), optional=("unit", "source"))
print(f"{len(data.read_scenarios())} scenarios, {len(data.errata())} errata, {len(energy)} rows of Table 5.2")

# the core install has no report extra: the command must say so, not print a traceback
run = subprocess.run([Path(sys.executable).with_name("smclab"), "report", "--notebooks", checkout / "notebooks", "--list-params"], capture_output=True, text=True)
assert run.returncode == 2 and "pip install 'smclab[report]'" in run.stderr, (run.returncode, run.stderr)
print(f"smclab {smclab.__version__} from {package}: ok")

"""The paper's data, in one place (SI units).

Tables 1 and 2, the single-fibre and network geometry, the loading and the PLA density of
the paper this application reproduces (MD of PLA nanofibres -> bond-based PD of fibrous mats).
Every other module of :mod:`pdnet.paper` takes its numbers from here.
"""
from __future__ import annotations

from ..scenes.networks import PAPER_NETWORK

__all__ = ["TABLE1", "TABLE2_CONSTANTS", "TABLE2", "CASES", "TABLE2_MATERIAL", "DENSITY", "HORIZON", "FIBRE",
           "SIZE", "CRACK_LENGTH", "BETA", "STRIP", "SPEED", "THETA0_NOTE", "EXPERIMENTS", "FIBRE_STRENGTH",
           "FIBRE_STRENGTH_SOURCE", "FIBRES_PER_PAIR", "NETWORK_SPACING"]

#: PLA density [kg/m^3] (the LAMMPS decks' 1.25 pg/um^3)
DENSITY = 1250.0

#: Table 1 (MD of the PLA nanofibres): E, nu, K, G0 of the pristine and the Ag-doped fibre
TABLE1 = {
    "pristine": {"E": "2.6 GPa", "nu": 0.22, "K": "1.542 GPa", "G0": "365 mJ/m^2"},
    "doped": {"E": "2.8 GPa", "nu": 0.19, "K": "1.503 GPa", "G0": "496 mJ/m^2"},
}

#: the horizon the paper calibrated on its single PD fibre (section 3.2) [m]
HORIZON = 60e-6

#: the paper's single PD fibre: 500 um long, 5 um grid, 50 um strips pulled at 1 um/us (= 1 m/s)
FIBRE = {"length": 500e-6, "spacing": 5e-6, "strip": 50e-6, "speed": 1.0}

#: Table 2's PMB constants (c [N/m^6]; 1 pg/(us^2 um^5) = 1e27 N/m^6) of the network cases
TABLE2_CONSTANTS = {
    "untreated": {"c": 0.6819e27, "s00": 0.00148},
    "doped": {"c": 0.6643e27, "s00": 0.00175},
}

#: the network cases of Table 2: (orientation, material)
CASES = [("aligned", "untreated"), ("aligned", "doped"), ("random", "untreated"), ("random", "doped")]

#: the network material of Table 2 made of each fibre of Table 1
TABLE2_MATERIAL = {"pristine": "untreated", "doped": "doped"}

#: Table 2, rows 1-4 (SI), and theta_0 (section 4.3: 70 deg, magnitude, in the aligned network;
#: none given for the random one)
TABLE2 = {
    ("aligned", "untreated"): {"E": 432e6, "strength": 4.71e6, "K_IC": 0.0927e6, "K_IIC": 0.0575e6, "theta0": 70.0},
    ("aligned", "doped"): {"E": 421e6, "strength": 4.65e6, "K_IC": 0.0915e6, "K_IIC": 0.0568e6, "theta0": 70.0},
    ("random", "untreated"): {"E": 411e6, "strength": 4.63e6, "K_IC": 0.0910e6, "K_IIC": 0.0570e6, "theta0": None},
    ("random", "doped"): {"E": 402e6, "strength": 4.57e6, "K_IC": 0.0898e6, "K_IIC": 0.0562e6, "theta0": None},
}
#: Table 2, rows 5-8: the experiments the paper compares with (SI; no toughness given)
EXPERIMENTS = [
    {"row": 5, "reference": "Magiera et al. 2017", "orientation": "random", "treatment": "blended with gelatine",
     "E": 459e6, "strength": 4.1e6},
    {"row": 6, "reference": "Lopresti et al. 2020", "orientation": "aligned", "treatment": "doped with HA microparticles",
     "E": 400e6, "strength": 8e6},
    {"row": 7, "reference": "Magiera et al. 2017", "orientation": "random", "treatment": "untreated",
     "E": 686e6, "strength": 10.6e6},
    {"row": 8, "reference": "Lopresti et al. 2020", "orientation": "aligned", "treatment": "untreated",
     "E": 250e6, "strength": 7e6},
]

#: the fibre's tensile strength sigma_f [Pa]. Table 1 gives none (the paper calibrates its PD
#: horizon on the MD force instead), so the fibre-resolved model takes it from the shipped MD runs
#: (``shared/md/kg_pristine``, ``kg_doped``): mdparams' peak stress at the README's LJ scales
#: (sigma = 0.5 nm, epsilon = 4e-21 J, mass = 1.66e-25 kg), +- 0.5 MPa (its standard error)
FIBRE_STRENGTH = {"pristine": 53.96e6, "doped": 54.69e6}
FIBRE_STRENGTH_SOURCE = ("not in Table 1: mdparams' peak stress of the shipped bead-spring MD fibre "
                         "(shared/md/kg_{pristine,doped}) at the README's LJ scales (0.5 nm, 4e-21 J, 1.66e-25 kg)")

THETA0_NOTE = "the paper gives |theta0| = 70 deg for the aligned network, without a sign"

#: the networks: 500 x 500 x 5 um, 150 fibres per face pair, points 5 um apart along a fibre (the
#: library's network builders default to this network, :data:`pdnet.scenes.networks.PAPER_NETWORK`,
#: which holds the numbers); a centre crack 2a = 200 um, mode I (90 deg to the load) or at
#: beta = 60 deg from the load; 50 um strips pulled at 1 um/us (= 1 m/s)
SIZE = PAPER_NETWORK["size"]
FIBRES_PER_PAIR = PAPER_NETWORK["fibres_per_pair"]
NETWORK_SPACING = PAPER_NETWORK["spacing"]
CRACK_LENGTH = 200e-6
BETA = 60.0
STRIP = 50e-6
SPEED = 1.0

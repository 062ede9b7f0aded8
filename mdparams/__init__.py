"""mdparams: elastic and fracture parameters of a nanofibre from a LAMMPS tensile run."""

"""File formats: HDF5 run files (+ XDMF sidecar) and LAMMPS ``atom_style peri`` data files."""

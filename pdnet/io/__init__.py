"""File formats: HDF5 run files (+ XDMF sidecar) and LAMMPS ``atom_style peri`` data files.

:mod:`pdnet.io.hdf5` holds the one run-file writer (:class:`~pdnet.io.hdf5.RunFile`; the one of a
Simulation's step loop is :class:`~pdnet.io.hdf5.RunWriter`) and the readers (``read_run``,
``last_checkpoint``, ``verify_run_file``); :mod:`pdnet.io.lammps_data` and
:mod:`pdnet.io.lammps_deck` read and write LAMMPS files.
"""

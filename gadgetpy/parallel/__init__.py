"""Running across MPI ranks: the communicator (comm.py), Peano-Hilbert domain decomposition and
particle exchange (domain.py), the distributed gravity tree (let.py), SPH ghosts (ghosts.py) and
parallel snapshot/IC I/O (pio.py), failure handling (failure.py: an error on one rank stops all) and
threads per rank (threads.py). A one-rank run uses the same code paths with a serial
communicator and never imports mpi4py."""

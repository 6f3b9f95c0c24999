"""Run under mpiexec by tests/mpi/test_restart_ranks.py: resume from OUTPUTDIR's restart files
(restart.read_restart on every rank, as a resumed run does), errors stopping the job as the
command line stops it.    restart_worker.py OUTPUTDIR SOURCE"""
import sys
from types import SimpleNamespace

from gadgetpy.io import restart
from gadgetpy.parallel import failure
from gadgetpy.parallel.comm import world


def main(output_dir, source):
    comm = world()
    try:
        restart.read_restart(SimpleNamespace(output_dir=output_dir, source=source, comm=comm, params={}))
    except Exception as err:
        failure.stop_job(err, comm)
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))

"""The communicator of a run: mpi4py underneath, a serial stand-in on one rank.

Every part of gadgetpy talks to ``sim.comm`` through this small interface, so that a one-rank
run never imports MPI and a module's code reads the same on any rank count:

    comm.rank, comm.size, comm.is_root
    comm.sum(x) / comm.min(x) / comm.max(x)   reductions of numbers or numpy arrays
    comm.exact_sum(x)          a float sum with the same bits on every rank count (summed on rank
                               0 in rank order of the per-rank partial sums is NOT that; this
                               gathers the addends and adds them in one fixed order)
    comm.alltoallv(rows, counts)  rows[i] sent to the rank of its block: rows must be grouped by
                               destination, counts[r] rows for rank r; any dtype and trailing
                               shape, sent as raw bytes (no pickling of particle data)
    comm.allgatherv(rows)      every rank's rows, concatenated in rank order
    comm.gatherv(rows, root)   every rank's rows, concatenated in rank order, on ``root`` only
                               (None elsewhere); counted in rows, so a rank may send > 2 GiB
    comm.split(color)          a communicator of the ranks with the same color (rank order kept)
    comm.allgather(obj), comm.bcast(obj), comm.barrier()   small Python objects only

Collective calls must be made by every rank in the same order. Integer and min/max reductions
are exact; ``sum`` of floats goes through MPI_Allreduce, whose order of addition is fixed for a
given rank count but not across rank counts: use it for logs, not for anything that feeds back
into the evolution.
"""
import os

import numpy as np


def launched_ranks():
    """The size of the MPI job as the launchers (MPICH/Hydra, Open MPI, PMIx, Slurm) announce it."""
    for key in ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS"):
        value = os.environ.get(key, "")
        if value.isdigit():
            return int(value)
    return 1


class SerialComm:
    rank = 0
    size = 1
    is_root = True
    mpi = None
    seconds = 0.0  # time spent in communication (MPIComm measures it)
    bytes_sent = 0

    def sum(self, x):
        return x

    def min(self, x):
        return x

    def max(self, x):
        return x

    def exact_sum(self, x):
        return x

    def alltoallv(self, rows, counts):
        rows = np.ascontiguousarray(rows)
        if int(np.sum(counts)) != len(rows):
            raise ValueError("alltoallv: counts do not add up to the number of rows")
        return rows.copy()

    def allgatherv(self, rows):
        return np.ascontiguousarray(rows).copy()

    def gatherv(self, rows, root=0):
        return np.ascontiguousarray(rows).copy()

    def split(self, color):
        return SerialComm()

    def free(self):
        pass

    def allgather(self, obj):
        return [obj]

    def bcast(self, obj, root=0):
        return obj

    def barrier(self):
        pass

    def abort(self, code=1):
        raise SystemExit(code)


class MPIComm:
    """Thin layer over an mpi4py communicator with numpy buffers."""

    def __init__(self, comm):
        from mpi4py import MPI

        self.mpi = MPI
        self.comm = comm
        self.seconds = 0.0  # wall time inside collective calls (waiting for slower ranks included)
        self.bytes_sent = 0  # payload of alltoallv / allgatherv / gatherv sent by this rank
        self.rank = comm.Get_rank()
        self.size = comm.Get_size()
        self.is_root = self.rank == 0

    def _reduce(self, x, op):
        a = np.array(x)  # a copy, C-contiguous
        out = np.empty_like(a)
        self.comm.Allreduce(a.reshape(-1), out.reshape(-1), op=op)
        if np.ndim(x) == 0:
            return out.item() if not isinstance(x, np.generic) else out[()]
        return out

    def sum(self, x):
        return self._reduce(x, self.mpi.SUM)

    def min(self, x):
        return self._reduce(x, self.mpi.MIN)

    def max(self, x):
        return self._reduce(x, self.mpi.MAX)

    def exact_sum(self, x):
        """Sum of per-rank float arrays of equal shape, added in rank order on every rank."""
        a = np.array(x, dtype=np.float64)
        allparts = np.empty((self.size, a.size))
        self.comm.Allgather(a.reshape(-1), allparts)
        total = allparts[0].copy()
        for r in range(1, self.size):
            total += allparts[r]
        return total.reshape(a.shape) if np.ndim(x) else float(total[0])

    def alltoallv(self, rows, counts):
        rows = np.ascontiguousarray(rows)
        counts = np.asarray(counts, dtype=np.int64)
        if counts.shape != (self.size,) or int(counts.sum()) != len(rows):
            raise ValueError("alltoallv: counts must have one entry per rank and add up to the rows")
        rowbytes = rows.dtype.itemsize * int(np.prod(rows.shape[1:], dtype=np.int64))
        self.bytes_sent += int((counts.sum() - counts[self.rank]) * rowbytes)
        recv_counts = np.empty(self.size, dtype=np.int64)
        self.comm.Alltoall(counts, recv_counts)
        out = np.empty((int(recv_counts.sum()),) + rows.shape[1:], dtype=rows.dtype)
        sb = counts * rowbytes
        rb = recv_counts * rowbytes
        sd = np.concatenate(([0], np.cumsum(sb)[:-1]))
        rd = np.concatenate(([0], np.cumsum(rb)[:-1]))
        self._big_alltoallv(rows.view(np.uint8).reshape(-1), sb, sd, out.view(np.uint8).reshape(-1), rb, rd)
        return out

    def _big_alltoallv(self, send, sb, sd, recv, rb, rd):
        # MPI counts are C ints: beyond 2 GiB per message, send in rounds of at most 1 GiB
        limit = 1 << 30
        if max(sb.max(initial=0), rb.max(initial=0), sd.max(initial=0), rd.max(initial=0)) < limit:
            self.comm.Alltoallv([send, (sb, sd), self.mpi.BYTE], [recv, (rb, rd), self.mpi.BYTE])
            return
        done_s = np.zeros_like(sb)
        done_r = np.zeros_like(rb)
        while True:
            cs = np.minimum(sb - done_s, limit)
            cr = np.minimum(rb - done_r, limit)
            if self.comm.allreduce(int(cs.sum() + cr.sum())) == 0:
                return
            s = np.concatenate([send[sd[r] + done_s[r]: sd[r] + done_s[r] + cs[r]] for r in range(self.size)])
            r_ = np.empty(int(cr.sum()), dtype=np.uint8)
            self.comm.Alltoallv([s, (cs, np.concatenate(([0], np.cumsum(cs)[:-1]))), self.mpi.BYTE],
                                [r_, (cr, np.concatenate(([0], np.cumsum(cr)[:-1]))), self.mpi.BYTE])
            off = 0
            for r in range(self.size):
                recv[rd[r] + done_r[r]: rd[r] + done_r[r] + cr[r]] = r_[off: off + cr[r]]
                off += cr[r]
            done_s += cs
            done_r += cr

    def allgatherv(self, rows):
        rows = np.ascontiguousarray(rows)
        rowbytes = rows.dtype.itemsize * int(np.prod(rows.shape[1:], dtype=np.int64))
        self.bytes_sent += int(rows.nbytes) * (self.size - 1)
        counts = np.array(self.comm.allgather(len(rows)), dtype=np.int64)
        out = np.empty((int(counts.sum()),) + rows.shape[1:], dtype=rows.dtype)
        rb = counts * rowbytes
        rd = np.concatenate(([0], np.cumsum(rb)[:-1]))
        self.comm.Allgatherv([rows.view(np.uint8).reshape(-1), self.mpi.BYTE],
                             [out.view(np.uint8).reshape(-1), (rb, rd), self.mpi.BYTE])
        return out

    def gatherv(self, rows, root=0):
        rows = np.ascontiguousarray(rows)
        rowbytes = rows.dtype.itemsize * int(np.prod(rows.shape[1:], dtype=np.int64))
        counts = np.array(self.comm.allgather(len(rows)), dtype=np.int64)
        if counts.sum() >= 2**31:
            raise ValueError("gatherv: more than 2**31 rows in total")
        out = np.empty((int(counts.sum()),) + rows.shape[1:], dtype=rows.dtype) if self.rank == root else None
        if rowbytes == 0:
            return out
        # one MPI datatype per row: counts and displacements in rows, not bytes
        rowtype = self.mpi.BYTE.Create_contiguous(rowbytes).Commit()
        try:
            send = [rows.view(np.uint8).reshape(-1), len(rows), rowtype]
            if self.rank != root:
                self.comm.Gatherv(send, None, root=root)
                return None
            displ = np.concatenate(([0], np.cumsum(counts)[:-1]))
            self.comm.Gatherv(send, [out.view(np.uint8).reshape(-1), (counts, displ), rowtype], root=root)
            return out
        finally:
            rowtype.Free()

    def split(self, color):
        return MPIComm(self.comm.Split(int(color), self.rank))

    def free(self):
        if self.comm != self.mpi.COMM_WORLD:
            self.comm.Free()

    def allgather(self, obj):
        return self.comm.allgather(obj)

    def bcast(self, obj, root=0):
        return self.comm.bcast(obj, root=root)

    def barrier(self):
        self.comm.Barrier()

    def abort(self, code=1):
        self.comm.Abort(code)


def _timed(method):
    """Accumulate the wall time of a collective call in ``self.seconds``."""
    import functools
    import time

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return method(self, *args, **kwargs)
        finally:
            self.seconds += time.perf_counter() - t0
    return wrapper


for _name in ("sum", "min", "max", "exact_sum", "alltoallv", "allgatherv", "gatherv", "allgather", "bcast", "barrier"):
    setattr(MPIComm, _name, _timed(getattr(MPIComm, _name)))

_WORLD = None


def comm_of(sim):
    """The communicator of a run (``sim.comm``), the serial one for objects without it (tests
    drive modules with minimal stand-ins of a Simulation)."""
    comm = getattr(sim, "comm", None)
    return comm if comm is not None else SerialComm()


def world():
    """The run's communicator: MPI_COMM_WORLD when started by an MPI launcher on more than one
    rank (mpi4py imported only then), the serial stand-in otherwise."""
    global _WORLD
    if _WORLD is None:
        if launched_ranks() > 1:
            from mpi4py import MPI

            _WORLD = MPIComm(MPI.COMM_WORLD)
            if _WORLD.size == 1:
                _WORLD = SerialComm()
        else:
            _WORLD = SerialComm()
    return _WORLD

"""Write files under a temporary name and rename them once complete.

A crash, a full disk or a killed job therefore never leaves a half-written file under a real
name. ``AtomicFiles`` handles a whole set (e.g. all files of a multi-file snapshot): nothing is
renamed until every file of the set is complete.
"""
import os


class AtomicFiles:
    def __init__(self, final_paths):
        self.final = [os.fspath(p) for p in final_paths]
        self.temporary = [f"{p}.tmp-{os.getpid()}" for p in self.final]

    def __enter__(self):
        return self.temporary

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None:
            for tmp in self.temporary:
                try:
                    os.remove(tmp)
                except FileNotFoundError:
                    pass
            return False
        for tmp, final in zip(self.temporary, self.final):
            os.replace(tmp, final)
        return False

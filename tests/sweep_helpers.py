"""What the sweep tests share."""

from concurrent.futures import ThreadPoolExecutor

__all__ = ["CountingExecutor"]


class CountingExecutor(ThreadPoolExecutor):
    """In-process serial executor that counts the runs submitted to it."""

    def __init__(self) -> None:
        super().__init__(max_workers=1)
        self.submitted = 0

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        return super().submit(fn, *args, **kwargs)

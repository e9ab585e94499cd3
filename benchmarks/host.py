"""What the benchmarks record about the machine they ran on.

The project's hosts have changed between sessions (an AMD EPYC, later an Intel Xeon): a speed
means little without the CPU that gave it, so every results file names it.
"""
import platform


def cpu_model():
    """The CPU's model name from /proc/cpuinfo (or what platform knows elsewhere)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"

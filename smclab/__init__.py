"""smclab: sliding-mode control of underactuated systems, after the thesis
*Robust Control of Under-actuated Systems via Sliding Modes*.

The package holds what the chapter notebooks share: plant models, the
input-output (canonical) form, the sliding-mode laws, a sampled-data
simulator, metrics and plots.
"""

__version__ = "0.1.0"

"""Run a core edit on the few tracks it concerns, then put them back in the whole sequence.

The edit tools copy and re-check every track of a sequence; on a 96-track capture that is
tens of milliseconds for a change to one key. Value, slope and mode edits and key insertion
and removal act on each named track alone, so :func:`on_tracks` hands the tool a sequence
of those tracks only and merges its result: the untouched tracks keep their very arrays
(the history shares them) and the time base becomes the union of the key times again.
"""

import numpy as np

from trackcore.sequence import Channel, Sequence


def subset(sequence, names):
    """A sequence of the tracks ``names`` only (their arrays shared, time base their own keys)."""
    times = np.unique(np.concatenate([sequence.times[sequence.channels[n].index] for n in names]))
    channels = {}
    for name in names:
        ch = sequence.channels[name]
        index = np.searchsorted(times, sequence.times[ch.index])
        channels[name] = Channel(index, ch.values, ch.slopes, ch.modes, ch.tension)
    return Sequence(times, channels, sequence.rate, sequence.meta)


def merge(sequence, edited):
    """``sequence`` with the tracks of ``edited`` in place of its own (new tracks go last)."""
    base = sequence.times
    times = {name: edited.times[ch.index] for name, ch in edited.channels.items()}
    if all(name in sequence.channels and np.array_equal(t, base[sequence.channels[name].index])
           for name, t in times.items()):
        union = base  # the same key times: every index stays
    else:
        union = np.union1d(base[_used_by_others(sequence, edited.channels)], edited.times)
        if np.array_equal(union, base):
            union = base
    channels = {}
    for name in list(sequence.channels) + [n for n in edited.channels if n not in sequence.channels]:
        if name in edited.channels:
            ch = edited.channels[name]
            channels[name] = Channel(np.searchsorted(union, times[name]), ch.values, ch.slopes, ch.modes, ch.tension)
        elif union is base:
            channels[name] = sequence.channels[name]  # Channels never change: the step before shares it
        else:
            ch = sequence.channels[name]
            channels[name] = Channel(np.searchsorted(union, base[ch.index]), ch.values, ch.slopes, ch.modes,
                                     ch.tension)
    return Sequence(union, channels, sequence.rate, sequence.meta)


def _used_by_others(sequence, names):
    """Instants of the time base keyed by a track not among ``names`` (bool mask)."""
    others = [ch.index for name, ch in sequence.channels.items() if name not in names]
    if not others:
        return np.zeros(sequence.times.size, dtype=bool)
    return np.bincount(np.concatenate(others), minlength=sequence.times.size) > 0


def on_tracks(sequence, names, edit, *args, **options):
    """``edit(subset, *args, dofs=names, **options)`` merged back into ``sequence``."""
    names = list(dict.fromkeys(names))
    return merge(sequence, edit(subset(sequence, names), *args, dofs=names, **options))

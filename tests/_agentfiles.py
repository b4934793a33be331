"""Helpers the agent-file tests share."""
import json

import numpy as np

from neurocausal.agentfile import _checksum, _text_array, read_agent_file


def rewrite(src, dst, edit):
    """Copy an agent file through ``edit(meta, arrays)``, with a fresh checksum."""
    meta, arrays = read_agent_file(src)
    edit(meta, arrays)
    arrays["meta"] = _text_array(json.dumps(meta))
    arrays["checksum"] = _text_array(_checksum(arrays))
    np.savez(dst, **arrays)
    return dst

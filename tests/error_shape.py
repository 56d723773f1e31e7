"""The shape of a bad-input message (docs/errors.md), shared by the tests that check one.

``photometria: error: [FILE[:LINE]: ]what is wrong (what was expected)`` on one line; the groups
``file`` and ``line`` hold the location where the message names one.
"""

import re

ERROR_LINE = re.compile(r"^photometria: error: (?:(?P<file>[^:]+)(?::(?P<line>\d+))?: )?\S.* \(.+\)$")

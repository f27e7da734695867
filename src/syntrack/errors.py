"""The one exception type for a user's mistake: the CLI prints its message on one line, exit 2."""

# every character str.splitlines breaks at, written as its escape: a message quoting a user's
# text (a key, a --set or --vary argument) stays one line whatever that text holds
_LINE_BREAKS = str.maketrans({c: repr(c)[1:-1]
                              for c in "\n\r\v\f\x1c\x1d\x1e\x85\u2028\u2029"})


class UserError(ValueError):
    """Bad input from a person (scenario value, flag, formula); the message names what is wrong.

    The message is kept to one line: line breaks in it are written as escapes (`\\n`)."""

    def __init__(self, message: str = ""):
        super().__init__(str(message).translate(_LINE_BREAKS))

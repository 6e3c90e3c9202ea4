"""The gate in front of `logos query`: a user's Cypher may only read the graph.

The read transaction already refuses writes; this gate also refuses what a read transaction allows
but an inspection query must not do: procedures (``CALL``), administration commands (``SHOW``,
``TERMINATE``, ``ALTER``, …), ``LOAD CSV``, ``USE`` of another database, query options. It scans the
text the way Cypher's lexer does (comments, string literals with escapes, backtick names with
doubled backticks) and admits a query only if it begins with a read clause and every clause keyword
in it is on the read allow-list; a name spelled like a clause keyword must be quoted with backticks. Outside string literals and backtick
names only ASCII is accepted, so no Unicode space, line break or look-alike can hide a word.
"""

from __future__ import annotations

import re

from logos_shared.errors import BadRequest

READ_STARTS = frozenset({"MATCH", "OPTIONAL", "WITH", "UNWIND", "RETURN"})
"""The words a read query may begin with: administration commands, query options (``CYPHER``,
``EXPLAIN``, ``PROFILE``) and ``USE`` all stand first, so they are refused here, known or not."""

READ_CLAUSES = READ_STARTS | frozenset({"WHERE", "ORDER", "SKIP", "OFFSET", "LIMIT", "UNION"})
"""The clauses a read query may contain."""

CLAUSE_KEYWORDS = READ_CLAUSES | frozenset("""
    CALL YIELD LOAD CSV USING PERIODIC COMMIT TRANSACTIONS SHOW TERMINATE CREATE MERGE DELETE DETACH
    NODETACH SET REMOVE DROP ALTER RENAME GRANT DENY REVOKE START STOP ENABLE DISABLE DEALLOCATE
    REALLOCATE FOREACH USE EXPLAIN PROFILE CYPHER FINISH INSERT LET FILTER IMPERSONATE
""".split())
"""Every word that begins a clause or a command in Cypher 5 or 25; those off the read list are refused
wherever they stand (in subqueries too)."""

_NUMBER = re.compile(r"0x[0-9A-Fa-f_]+|0o[0-7_]+|[0-9_]+(?:[eE][0-9_]*)?")
_BLANK = " \t\n\r\f"
_NAME_START = frozenset("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_")
_NAME_PART = _NAME_START | frozenset("0123456789")


class QueryRefused(BadRequest):
    """A query the read gate does not admit; the message names the word or construct and its offset."""


def _refuse(why: str, offset: int) -> QueryRefused:
    return QueryRefused(f"query refused: {why} (at character {offset})", offset=offset)


def _printable_ascii(text: str, start: int, end: int) -> None:
    for i in range(start, end):
        if not (" " <= text[i] <= "~" or text[i] in _BLANK):
            raise _refuse(f"character {text[i]!r} outside a string literal", i)


def _end_of_quoted(text: str, start: int) -> int:
    """Index just past the string literal or backtick name that opens at `start`."""
    quote, i, n = text[start], start + 1, len(text)
    while i < n:
        c = text[i]
        if quote != "`" and c == "\\":
            i += 2
            continue
        if c == quote:
            if quote == "`" and i + 1 < n and text[i + 1] == "`":
                i += 2  # a doubled backtick stands for one
                continue
            return i + 1
        i += 1
    raise _refuse("unterminated " + ("backtick name" if quote == "`" else "string literal"), start)


def check_read_query(text: str) -> None:
    """Raise `QueryRefused` unless `text` is a query the read gate admits."""
    i, n = 0, len(text)
    previous = ""  # the last significant character outside comments
    first_word_seen = False
    while i < n:
        c = text[i]
        if c in "'\"`":
            if not first_word_seen:
                raise _refuse("a read query begins with a clause, not a quoted text", i)
            i = _end_of_quoted(text, i)
            previous = c
        elif text.startswith("//", i):
            end = n
            for stop in "\n\r":
                found = text.find(stop, i)
                if found != -1:
                    end = min(end, found)
            _printable_ascii(text, i, end)
            i = end
        elif text.startswith("/*", i):
            end = text.find("*/", i + 2)
            if end == -1:
                raise _refuse("unterminated comment", i)
            _printable_ascii(text, i, end)
            i = end + 2
        elif c in _NAME_START:
            start = i
            while i < n and text[i] in _NAME_PART:
                i += 1
            word = text[start:i].upper()
            if not first_word_seen and word not in READ_STARTS:
                raise _refuse(f"a read query begins with {', '.join(sorted(READ_STARTS))}, not {word}", start)
            first_word_seen = True
            # after '.' a word is a property or namespace, after '$' a parameter: never a keyword
            if previous not in (".", "$") and word in CLAUSE_KEYWORDS and word not in READ_CLAUSES:
                raise _refuse(f"{word} is not allowed in a read query (quote a name like it with backticks)",
                              start)
            previous = "a"
        elif c.isascii() and c.isdigit():
            start = i
            while i < n and text[i] in _NAME_PART:
                i += 1
            if not _NUMBER.fullmatch(text[start:i]):
                raise _refuse(f"malformed number {text[start:i]!r}", start)
            previous = "0"
        elif c in _BLANK:
            i += 1
        elif c == ";":
            if text[i + 1:].strip(_BLANK):
                raise _refuse("only one statement is allowed", i)
            i += 1
        else:
            _printable_ascii(text, i, i + 1)
            if not first_word_seen:
                raise _refuse(f"a read query begins with a clause, not {c!r}", i)
            previous = c
            i += 1
    if not first_word_seen:
        raise _refuse("no clause", 0)

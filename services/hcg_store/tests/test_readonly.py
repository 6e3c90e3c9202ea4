"""The read gate of `logos query`: read queries pass, everything else is refused however it is spelled."""

from __future__ import annotations

import pytest

from logos_hcg_store.readonly import QueryRefused, check_read_query

ADMITTED = [
    "MATCH (e:Entity) RETURN e.name AS name ORDER BY name",
    "MATCH (n) WHERE n.name = 'CALL db.labels()' RETURN n",  # the keyword is text in a string
    'MATCH (n) WHERE n.note = "it said \\" CALL x" RETURN n',
    "MATCH (n:`Set`) RETURN n.`call` AS `LOAD CSV`",  # quoted names
    "MATCH (n) RETURN n.set, n.delete, $create LIMIT 5",  # properties and parameters
    "MATCH (n) // CALL in a comment\nRETURN n",
    "MATCH (n) /* SHOW TRANSACTIONS */ RETURN count(*) AS c",
    "MATCH (a)-[r]->(b) RETURN type(r), labels(a), range(1, 3), 1.5e3, 0x1F SKIP 1 LIMIT 2",
    "OPTIONAL MATCH (n) WITH n UNWIND [1, 2] AS x RETURN x UNION RETURN 3 AS x",
    "MATCH (n) WHERE EXISTS { MATCH (n)-->() } RETURN COUNT { (n)--() } AS degree;",
    "MATCH (n) RETURN 'ünïcode in a string', `ünïcode name`",
]

REFUSED = [
    ("LOAD CSV FROM 'file:///etc/passwd' AS r RETURN r", "LOAD"),
    ("MATCH (n) WITH n LIMIT 1 LOAD CSV FROM 'http://127.0.0.1/' AS r RETURN r", "LOAD"),
    ("CALL db.labels()", "begins with"),
    ("MATCH (n) CALL db.labels() YIELD label RETURN label", "CALL"),
    ("MATCH (n) WITH n LIMIT 1 CALL { MATCH (m) RETURN m } RETURN n", "CALL"),
    ("MATCH (n) WHERE EXISTS { CALL db.labels() YIELD label RETURN label } RETURN n", "CALL"),
    ("match (n) cAlL db.labels() yield label return label", "CALL"),
    ("SHOW TRANSACTIONS", "begins with"),
    ("TERMINATE TRANSACTIONS 'neo4j-transaction-1'", "begins with"),
    ("USING PERIODIC COMMIT LOAD CSV FROM 'file:///x' AS r RETURN r", "begins with"),
    ("MATCH (n) USING INDEX n:Entity(name) RETURN n", "USING"),
    ("EXPLAIN MATCH (n) RETURN n", "begins with"),
    ("CYPHER runtime=slotted MATCH (n) RETURN n", "begins with"),
    ("USE system SHOW USERS", "begins with"),
    ("MATCH (n) DETACH DELETE n", "DETACH"),
    ("MATCH (n) SET n.x = 1", "SET"),
    ("MATCH (n) FOREACH (x IN [1] | CREATE ())", "FOREACH"),
    ("MATCH (n) RETURN n; SHOW USERS", "one statement"),
    ("MATCH (n) WITH n LIMIT 1CALL db.labels() YIELD label RETURN label", "malformed number"),
    ("MATCH (n) // a comment\u2028CALL db.labels() YIELD label RETURN label", "character"),
    ("MATCH (n)\u00a0CALL db.labels() YIELD label RETURN label", "character"),
    ("MATCH (n) RETURN n /* unterminated", "unterminated comment"),
    ("MATCH (n) WHERE n.x = 'unterminated RETURN n", "unterminated string"),
    ("MATCH (n) RETURN n.`a``b` CALL x()", "CALL"),  # a doubled backtick does not end the name
    ("MATCH (n) WHERE n.x = 'a\\'b' CALL x() RETURN n", "CALL"),  # an escaped quote does not end the string
    ("MATCH (n) RETURN ＣＡＬＬ", "character"),  # full-width look-alikes
    ("`MATCH` (n) RETURN n", "begins with"),
    ("", "no clause"),
]


@pytest.mark.parametrize("query", ADMITTED)
def test_read_queries_pass(query):
    check_read_query(query)


@pytest.mark.parametrize("query,why", REFUSED)
def test_other_queries_are_refused_naming_why(query, why):
    with pytest.raises(QueryRefused, match="query refused") as caught:
        check_read_query(query)
    assert why.lower() in str(caught.value).lower()
    assert "offset" in caught.value.detail

"""Validates JUnit XML files against tests/python/junit.xsd with lxml; prints each
file's problems and exits 1 if any (tests/campaign.rs runs it)."""

import sys
from pathlib import Path

from lxml import etree

schema = etree.XMLSchema(etree.parse(str(Path(__file__).with_name("junit.xsd"))))
bad = False
for path in sys.argv[1:]:
    document = etree.parse(path)
    if schema.validate(document):
        print(f"{path}: valid")
        continue
    bad = True
    for error in schema.error_log:
        print(f"{path}:{error.line}: {error.message}")
sys.exit(1 if bad else 0)

# Copyright 2026 invdyn_ros maintainers. Licensed under the Apache License, Version 2.0.
"""
Safe XML parsing for robot descriptions that arrive from topics, parameters and bags.

A URDF is text from outside: external entities are never resolved (``<!ENTITY x SYSTEM
"file:///etc/passwd">`` is refused before anything is read) and internal entity expansion is
bounded, so a "billion laughs" document fails at its declarations instead of filling memory.
"""
import re
from typing import Dict, Optional, Union
from xml.etree import ElementTree
from xml.parsers import expat

from invdyn_ros.errors import URDFError

MAX_DOCUMENT_BYTES = 32 * 1024 * 1024
MAX_ENTITY_EXPANSION = 64 * 1024
MAX_TEXT_EXPANSION = 4 * 1024 * 1024
MAX_DEPTH = 64
# Any entity name, not only ASCII ones ('&é0;' is valid XML); character references never match.
_ENTITY_REF = re.compile(rb'&([^\s&;#<>"\']+);')


class _Guard:
    """Expat handlers that refuse external entities and bound every entity's expansion."""

    def __init__(self, data: bytes, parser: 'expat.XMLParserType', text_limit: int) -> None:
        self.data = data
        self.parser = parser
        self.expanded: Dict[str, int] = {}
        self.text = 0
        self.text_limit = text_limit
        self.depth = 0

    def doctype(self, name: str, system_id: Optional[str], public_id: Optional[str],
                has_internal_subset: bool) -> None:
        if system_id is not None or public_id is not None:
            raise URDFError(f"XML external DTD '{system_id or public_id}' is not allowed in a "
                            'robot description')

    def doctype_end(self) -> None:
        # Every entity is declared now and nothing after the DTD is expanded yet: bound what the
        # references in the rest of the document (attribute values included) would expand to.
        body = self.data[self.parser.CurrentByteIndex:]
        total = 0
        for ref in _ENTITY_REF.findall(body):
            total += self.expanded.get(ref.decode('utf-8', 'replace'), 0)
            if total > self.text_limit:
                raise URDFError(f'XML entity references expand to more than {self.text_limit} '
                                'characters (entity expansion attack?)')

    def declaration(self, name: str, *args: object) -> None:
        # <!ATTLIST> defaults are copied onto every element and <!ELEMENT> models are never
        # needed: a URDF's DTD may only declare entities.
        raise URDFError(f"XML declaration for '{name}' is not allowed in a robot description "
                        '(only <!ENTITY> is)')

    def start(self, name: str, attributes: Dict[str, str]) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise URDFError(f'XML elements nest deeper than {MAX_DEPTH} levels (at <{name}>)')

    def end(self, name: str) -> None:
        self.depth -= 1

    def skipped_entity(self, name: str, is_parameter: bool) -> None:
        raise URDFError(f"XML entity '{name}' is not defined in the document")

    def entity_decl(self, name: str, is_parameter: bool, value: Optional[str],
                    base: Optional[str], system_id: Optional[str], public_id: Optional[str],
                    notation: Optional[str]) -> None:
        if is_parameter or system_id is not None or public_id is not None or value is None:
            raise URDFError(f"XML entity '{name}': external and parameter entities are not "
                            'allowed in a robot description')
        size = len(value)
        for ref in _ENTITY_REF.findall(value.encode('utf-8')):
            size += self.expanded.get(ref.decode('utf-8'), 0)
            if size > MAX_ENTITY_EXPANSION:
                break
        if size > MAX_ENTITY_EXPANSION:
            raise URDFError(f"XML entity '{name}' expands to more than {MAX_ENTITY_EXPANSION} "
                            'characters (entity expansion attack?)')
        self.expanded[name] = size

    def external_ref(self, context: str, base: Optional[str], system_id: Optional[str],
                     public_id: Optional[str]) -> int:
        raise URDFError(f"XML external entity '{system_id}' is not allowed")

    def character_data(self, data: str) -> None:
        self.text += len(data)
        if self.text > self.text_limit:
            raise URDFError(f'XML text expands to more than {self.text_limit} characters '
                            '(entity expansion attack?)')


def parse_xml(xml: Union[str, bytes]) -> ElementTree.Element:
    """Parse untrusted XML into an ElementTree element, or raise URDFError saying why."""
    # A str is already decoded: its XML declaration must not make expat decode it again.
    encoding = 'utf-8' if isinstance(xml, str) else None
    data = xml.encode('utf-8') if isinstance(xml, str) else bytes(xml)
    if len(data) > MAX_DOCUMENT_BYTES:
        raise URDFError(f'robot description is {len(data)} bytes; the limit is '
                        f'{MAX_DOCUMENT_BYTES}')
    if not data.strip():
        raise URDFError('robot description is empty')
    checker = expat.ParserCreate(encoding)
    guard = _Guard(data, checker, max(MAX_TEXT_EXPANSION, 2 * len(data)))
    checker.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    checker.StartDoctypeDeclHandler = guard.doctype
    checker.EndDoctypeDeclHandler = guard.doctype_end
    checker.SkippedEntityHandler = guard.skipped_entity
    checker.AttlistDeclHandler = guard.declaration
    checker.ElementDeclHandler = guard.declaration
    checker.StartElementHandler = guard.start
    checker.EndElementHandler = guard.end
    checker.EntityDeclHandler = guard.entity_decl
    checker.ExternalEntityRefHandler = guard.external_ref
    checker.CharacterDataHandler = guard.character_data
    try:
        checker.Parse(data, True)
    except expat.ExpatError as err:
        raise URDFError(f'robot description is not well-formed XML: {err}') from None
    # The checked document is now known to be bounded and self-contained: build the tree.
    try:
        builder = ElementTree.XMLParser(encoding=encoding)
        builder.feed(data)
        return builder.close()
    except ElementTree.ParseError as err:
        raise URDFError(f'robot description is not well-formed XML: {err}') from None

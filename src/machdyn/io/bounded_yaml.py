"""YAML composed within limits, for every YAML text machdyn reads (model files, process
files, manifests of reduced bodies).

The nesting depth and the number of values once aliases (``*name``) and merge keys (``<<``)
are expanded are counted while the node tree is composed, before anything is built or
walked, so that a hostile or broken file (an alias bomb, a list nested ten thousand deep)
is refused at its line instead of exhausting memory, time or the recursion limit. An alias
inside its own anchor (a structure without end) is refused too. Scanning and parsing use
libyaml where PyYAML has it; composing stays in Python, where it is counted.
"""

from __future__ import annotations

import yaml

try:  # libyaml scans and parses in C, six times faster
    from yaml.cyaml import CParser as _CParser
except ImportError:  # pragma: no cover - PyYAML without libyaml
    _CParser = None

#: whether libyaml parses (its marks count UTF-8 bytes, PyYAML's characters)
LIBYAML = _CParser is not None
#: the scanner and parser classes a loader derives from
PARSER = ((_CParser,) if _CParser is not None
          else (yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser))


class Refused(Exception):
    """Well-formed YAML that machdyn will not read; ``mark`` is where."""

    def __init__(self, message: str, mark):
        super().__init__(message)
        self.message = message
        self.mark = mark


class BoundedComposer(yaml.composer.Composer):
    """A composer that counts depth and expanded size against ``max_depth`` and
    ``max_values`` (class attributes of the loader) and raises :class:`Refused` with the
    loader's own ``too_deep()`` and ``too_big()`` messages. A loader derives from it, from
    :data:`PARSER`, a constructor and a resolver, and calls :meth:`start` in its
    ``__init__`` (see :func:`init_loader`)."""

    max_depth = 64
    max_values = 250_000

    def too_deep(self) -> str:
        return f"lists and mappings are nested deeper than {self.max_depth} levels"

    def too_big(self) -> str:
        return f"more than {self.max_values:,} values once aliases are expanded"

    def start(self) -> None:
        self._depth = 0
        #: values of the document so far, aliases and merge keys expanded
        self._total = 0
        #: id(node) -> (values in it once aliases are expanded, its height)
        self._sizes: dict[int, tuple[int, int]] = {}

    def _count(self, n: int, mark) -> None:
        self._total += n
        if self._total > self.max_values:
            raise Refused(self.too_big(), mark)

    def compose_node(self, parent, index):
        mark = self.peek_event().start_mark
        if self.check_event(yaml.AliasEvent):
            node = super().compose_node(parent, index)
            size = self._sizes.get(id(node))
            if size is None:
                raise Refused("an alias refers to a list or mapping that contains it (a "
                              "structure without end)", mark)
            if self._depth + size[1] > self.max_depth:
                raise Refused(self.too_deep(), mark)
            self._count(size[0], mark)
            return node
        if self._depth >= self.max_depth:
            raise Refused(self.too_deep(), mark)
        self._count(1, mark)
        self._depth += 1
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if isinstance(node, yaml.ScalarNode):
            size = (1, 1)
        else:
            kids = (node.value if isinstance(node, yaml.SequenceNode)
                    else [x for pair in node.value for x in pair])
            below = [self._sizes[id(k)] for k in kids]
            size = (1 + sum(n for n, _ in below), 1 + max((h for _, h in below), default=0))
        self._sizes[id(node)] = size
        return node

    def flatten_mapping(self, node):  # merge keys (<<) copy values: count them too
        before = {id(k) for k, _ in node.value}
        super().flatten_mapping(node)
        self._count(sum(self._sizes.get(id(k), (1, 1))[0] + self._sizes.get(id(v), (1, 1))[0]
                        for k, v in node.value if id(k) not in before), node.start_mark)


def init_loader(loader, stream) -> None:
    """Initialise a loader made of :data:`PARSER`, :class:`BoundedComposer`, PyYAML's
    ``SafeConstructor`` and ``Resolver`` on ``stream``."""
    if _CParser is not None:
        _CParser.__init__(loader, stream)
    else:  # pragma: no cover
        yaml.reader.Reader.__init__(loader, stream)
        yaml.scanner.Scanner.__init__(loader)
        yaml.parser.Parser.__init__(loader)
    yaml.composer.Composer.__init__(loader)
    yaml.constructor.SafeConstructor.__init__(loader)
    yaml.resolver.Resolver.__init__(loader)
    loader.start()

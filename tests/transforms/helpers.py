"""The transform checklist is public: :func:`asvrl.testing.check_transform`."""

from asvrl.testing import check_transform


def run_checklist(make_transform):
    check_transform(make_transform)

"""Expand an Ambit context document with a standard JSON-LD processor (pyld).

    echo '{"@context": "https://ambit.invalid/context/ambit.jsonld", ...}' | \
        python3 ambit_jsonld_expand.py [path/to/ambit.jsonld]

Ambit's context IRI is served from the local file (schemas/context/ambit.jsonld by
default), never fetched. Prints the expanded document (SOSA IRIs) as JSON.
"""

import json
import os
import sys

from pyld import jsonld

AMBIT_CONTEXT_IRI = "https://ambit.invalid/context/ambit.jsonld"
HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_CONTEXT = os.path.join(HERE, "..", "..", "schemas", "context", "ambit.jsonld")


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else DEFAULT_CONTEXT
    with open(path, encoding="utf-8") as f:
        context = json.load(f)

    def loader(url, options=None):
        if url != AMBIT_CONTEXT_IRI:
            raise jsonld.JsonLdError(f"only Ambit's context is served here, not {url}",
                                     "jsonld.LoadDocumentError", code="loading document failed")
        return {"contentType": "application/ld+json", "contextUrl": None,
                "documentUrl": url, "document": context}

    jsonld.set_document_loader(loader)
    doc = json.load(sys.stdin)
    print(json.dumps(jsonld.expand(doc), indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())

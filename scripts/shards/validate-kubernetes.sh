#!/usr/bin/env bash
# Checks scripts/shards/kubernetes.yaml against the Kubernetes API's JSON schemas, strictly
# (unknown fields rejected), with kubernetes-validate from PyPI (it carries the schemas, so
# it needs no cluster and no network beyond the install). kubeconform is not packaged for
# Debian, PyPI or npm; kubernetes-validate checks the same schemas. A mutated copy with a
# misspelt field and a mistyped value must be rejected, so the check is known to bite.
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/k8s-venv
[ -x "$venv/bin/python" ] || python3 -m venv "$venv"
"$venv/bin/pip" install --quiet --disable-pip-version-check "kubernetes-validate==1.37.0"
manifest=scripts/shards/kubernetes.yaml
"$venv/bin/kubernetes-validate" --strict -k 1.37.0 "$manifest"
bad=$(mktemp --suffix=.yaml)
trap 'rm -f "$bad"' EXIT
for mutation in 's/  backoffLimit: 2/  backofLimit: 2/' 's/completions: 8/completions: eight/'; do
  sed "$mutation" "$manifest" > "$bad"
  if "$venv/bin/kubernetes-validate" --strict -k 1.37.0 --quiet "$bad" > /dev/null 2>&1; then
    echo "validate-kubernetes: the mutant '$mutation' passed the schema check"
    exit 1
  fi
done
echo "validate-kubernetes: $manifest valid (Kubernetes 1.37 schemas, strict); 2 mutants rejected"

#!/usr/bin/env bash
# Install (if missing) and start Debian's PostgreSQL, create a test database and a password role,
# print the database's URL on loopback (TCP 127.0.0.1).
set -euo pipefail
if ! command -v pg_lsclusters >/dev/null 2>&1; then
  apt-get update -qq >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq postgresql >&2
fi
read -r version cluster port _ < <(pg_lsclusters -h | head -n 1) || true
if [ -z "${version:-}" ]; then
  version=$(ls /usr/lib/postgresql | sort -n | tail -n 1)
  cluster=main
  pg_createcluster "$version" "$cluster" >&2
  port=$(pg_lsclusters -h | awk '{print $3; exit}')
fi
pg_ctlcluster "$version" "$cluster" start >&2 || true  # fails harmlessly when it is running
for _ in $(seq 30); do pg_isready -q && break; sleep 1; done
su postgres -c "psql -qtAc \"SELECT 1 FROM pg_roles WHERE rolname='root'\"" | grep -q 1 \
  || su postgres -c "createuser --superuser root" >&2
psql -qc "ALTER ROLE root PASSWORD 'sb3hgat'" postgres >&2
psql -qtAc "SELECT 1 FROM pg_database WHERE datname='sb3_hgat_test'" postgres | grep -q 1 || createdb sb3_hgat_test >&2
echo "postgresql://root:sb3hgat@127.0.0.1:${port}/sb3_hgat_test"

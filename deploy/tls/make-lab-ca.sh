#!/usr/bin/env bash
# A lab CA and the certificates of the router deployment
# (deploy/zenoh/router.json5, client.json5), with openssl.
#
#   deploy/tls/make-lab-ca.sh OUT_DIR [NODE ...]
#
# Writes into OUT_DIR:
#   ca.pem, ca.key              the lab CA (10 years; keep ca.key off the robots)
#   router.pem, router.key      the router's server certificate, for
#                               router.skillmem.lan (and localhost, 127.0.0.1)
#   <node>.pem, <node>.key      a client certificate per node, common name
#                               <node>.skillmem.lan: the names the ACL's
#                               subjects list (default nodes: learner-1 edge-1 edge-2)
#
# On each host, copy ca.pem and that host's pair to /etc/skillmem/tls/ as
# ca.pem and node.pem/node.key (router: router.pem/router.key). Existing
# files in OUT_DIR are not overwritten: delete them to reissue.
set -euo pipefail

out="${1:?usage: make-lab-ca.sh OUT_DIR [NODE ...]}"
shift || true
nodes=("$@")
if [ ${#nodes[@]} -eq 0 ]; then nodes=(learner-1 edge-1 edge-2); fi
domain="skillmem.lan"
mkdir -p "$out"
cd "$out"
umask 077

if [ ! -e ca.key ]; then
  openssl req -x509 -newkey rsa:3072 -sha256 -days 3650 -nodes \
    -keyout ca.key -out ca.pem -subj "/CN=skillmem lab CA" \
    -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign" 2>/dev/null
  echo "made ca.pem"
fi

# issue NAME CN SAN EXTENDED_KEY_USAGE
issue() {
  local name="$1" cn="$2" san="$3" eku="$4"
  if [ -e "$name.pem" ]; then echo "kept $name.pem"; return; fi
  openssl req -newkey rsa:2048 -sha256 -nodes -keyout "$name.key" \
    -out "$name.csr" -subj "/CN=$cn" 2>/dev/null
  printf 'subjectAltName=%s\nextendedKeyUsage=%s\nbasicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyEncipherment\n' \
    "$san" "$eku" > "$name.ext"
  openssl x509 -req -sha256 -days 825 -in "$name.csr" -CA ca.pem -CAkey ca.key \
    -CAcreateserial -out "$name.pem" -extfile "$name.ext" 2>/dev/null
  rm -f "$name.csr" "$name.ext"
  echo "made $name.pem (CN=$cn)"
}

issue router "router.$domain" "DNS:router.$domain,DNS:localhost,IP:127.0.0.1" serverAuth
for n in "${nodes[@]}"; do
  issue "$n" "$n.$domain" "DNS:$n.$domain" clientAuth
done
for f in router "${nodes[@]}"; do
  openssl verify -CAfile ca.pem "$f.pem" >/dev/null
done
echo "all certificates verify against ca.pem"

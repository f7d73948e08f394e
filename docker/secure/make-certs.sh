#!/bin/sh
# A TEST certificate authority and the certificates of tether's secure profile (docs/deploy.md).
#
#   docker/secure/make-certs.sh OUT [SAN ...]
#
# writes into OUT (created, mode 0700):
#   ca.pem       the CA certificate: every client trusts it (transport/link/tls/root_ca_certificate)
#   ca.key       the CA's private key: keep it off every host, it signs new certificates
#   router.pem   the router's certificate, signed by the CA (transport/link/tls/listen_certificate)
#   router.key   its private key, on the router's host only (transport/link/tls/listen_private_key)
#   world.pem, agent.pem, monitor.pem and their .key files: one client certificate per role
#                (CN = the role), for the optional mutual TLS of docs/deploy.md
#
# The router's certificate names DNS:router (the compose service), DNS:localhost and IP:127.0.0.1,
# and every further SAN given, e.g. `IP:10.0.0.5` or `DNS:router.example.org`: a client checks that
# the host of its tls/HOST:PORT endpoint is one of them. Every certificate is valid for DAYS days
# (environment, default 30). Nothing here is for production: it is a throw-away CA for tests and
# trials; a real deployment uses its own PKI. Generated files are never committed.
set -eu

if [ $# -lt 1 ]; then
    echo "usage: $0 OUT [SAN ...]   (SAN like IP:10.0.0.5 or DNS:router.example.org)" >&2
    exit 2
fi
out=$1
shift
days=${DAYS:-30}
command -v openssl >/dev/null || { echo "$0: openssl is needed" >&2; exit 1; }

sans="DNS:router,DNS:localhost,IP:127.0.0.1"
for san in "$@"; do
    case $san in
        IP:* | DNS:*) sans="$sans,$san" ;;
        *) echo "$0: a SAN is IP:<address> or DNS:<name>, got '$san'" >&2; exit 2 ;;
    esac
done

umask 077
mkdir -p "$out"
chmod 700 "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

key() { # a P-256 private key, PKCS#8 PEM
    openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2>/dev/null
}

key "$out/ca.key"
cat >"$tmp/ca.ext" <<EOF
basicConstraints = critical, CA:TRUE, pathlen:0
keyUsage = critical, keyCertSign, cRLSign
subjectKeyIdentifier = hash
EOF
openssl req -new -key "$out/ca.key" -subj "/O=tether test/CN=tether test CA" -out "$tmp/ca.csr"
openssl x509 -req -in "$tmp/ca.csr" -signkey "$out/ca.key" -days "$days" -sha256 \
    -extfile "$tmp/ca.ext" -out "$out/ca.pem" 2>/dev/null

issue() { # issue NAME EXTENDED_KEY_USAGE [SUBJECT_ALT_NAMES]
    key "$out/$1.key"
    {
        echo "basicConstraints = critical, CA:FALSE"
        echo "keyUsage = critical, digitalSignature"
        echo "extendedKeyUsage = $2"
        echo "subjectKeyIdentifier = hash"
        echo "authorityKeyIdentifier = keyid"
        [ -z "${3:-}" ] || echo "subjectAltName = $3"
    } >"$tmp/$1.ext"
    openssl req -new -key "$out/$1.key" -subj "/O=tether test/CN=$1" -out "$tmp/$1.csr"
    openssl x509 -req -in "$tmp/$1.csr" -CA "$out/ca.pem" -CAkey "$out/ca.key" -CAcreateserial \
        -CAserial "$tmp/ca.srl" -days "$days" -sha256 -extfile "$tmp/$1.ext" -out "$out/$1.pem" 2>/dev/null
    openssl verify -CAfile "$out/ca.pem" "$out/$1.pem" >/dev/null
}

issue router serverAuth "$sans"
for role in world agent monitor; do
    issue "$role" clientAuth "DNS:$role"
done
chmod 644 "$out"/*.pem
echo "$out: ca.pem, router.pem (SAN $sans), world.pem, agent.pem, monitor.pem and their keys"

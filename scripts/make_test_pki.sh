#!/usr/bin/env bash
# Makes a TEST public-key infrastructure for liftmpc's DDS Security profile
# (profiles/secure.xml, docs/security.md) with openssl:
#
#   OUTDIR/ca.pem, ca.key                     the test CA (identity CA and permissions CA)
#   OUTDIR/<who>.pem, <who>.key               identity certificate + private key of
#                                             service, client, estimator, legacy
#   OUTDIR/governance.xml -> governance.p7s   domain rules, signed by the CA
#   OUTDIR/permissions.xml -> permissions.p7s one grant per identity, signed by the CA
#
#   scripts/make_test_pki.sh OUTDIR [DOMAIN_MIN DOMAIN_MAX]   (domains default 0..230)
#
# Identities and what their grants allow (everything else is denied):
#   service    subscribes definition, removal, estimate; publishes status, solution;
#              group/member both ways and reads status (docs/scale-out.md)
#   client     publishes definition, removal, estimate; subscribes status, solution
#   estimator  publishes estimate; subscribes solution (solve and subscribe only)
#   legacy     the client's topics under the liftmpc names only (as every grant was
#              before the ROS 2 names): the tests' identity without the rt/ grants
# service, client and estimator are granted each topic under both namings
# (docs/dds.md "Naming"): liftmpc/<name> and, for --ros2-names, rt/liftmpc/<name>;
# the governance protects both (topic rules liftmpc/* and rt/liftmpc/*).
#
# Keys are ECDSA P-256, certificates valid for 30 days, no passphrase: for tests
# and trying things out only. A deployment makes its own CA, keeps the CA key
# offline and writes its own grants (see docs/security.md).
set -euo pipefail
out="${1:?usage: make_test_pki.sh OUTDIR [DOMAIN_MIN DOMAIN_MAX]}"
dmin="${2:-0}"
dmax="${3:-230}"
command -v openssl >/dev/null || { echo "make_test_pki.sh: openssl not found (scripts/setup.sh installs it)" >&2; exit 1; }
mkdir -p "$out"
cd "$out"

subject() { echo "/C=XX/O=liftmpc test/CN=liftmpc-$1"; }
# The subject as the permissions file names it (RFC 2253 order: CN first).
rfc2253() { echo "CN=liftmpc-$1, O=liftmpc test, C=XX"; }

openssl ecparam -name prime256v1 -genkey -noout -out ca.key 2>/dev/null
openssl req -new -x509 -key ca.key -out ca.pem -days 30 -sha256 -subj "/C=XX/O=liftmpc test/CN=liftmpc test CA" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" 2>/dev/null

for who in service client estimator legacy; do
  openssl ecparam -name prime256v1 -genkey -noout -out "$who.key.ec" 2>/dev/null
  # PKCS#8 (Fast DDS reads both; PKCS#8 is what openssl 3 writes by default elsewhere)
  openssl pkcs8 -topk8 -nocrypt -in "$who.key.ec" -out "$who.key"
  rm -f "$who.key.ec"
  openssl req -new -key "$who.key" -out "$who.csr" -subj "$(subject "$who")" 2>/dev/null
  openssl x509 -req -in "$who.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -out "$who.pem" -days 30 -sha256 \
    2>/dev/null
  rm -f "$who.csr"
done
rm -f ca.srl

cat > governance.xml <<EOF
<?xml version="1.0" encoding="utf-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>liftmpc/*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
        <topic_rule>
          <topic_expression>rt/liftmpc/*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF

both_namings() {  # liftmpc/x ... -> liftmpc/x rt/liftmpc/x ...
  local t
  for t in $1; do printf '%s rt/%s ' "$t" "$t"; done
}

grant() {  # grant WHO "publish topics" "subscribe topics"
  local who="$1" pub="$2" sub="$3" t
  echo "    <grant name=\"liftmpc-$who\">"
  echo "      <subject_name>$(rfc2253 "$who")</subject_name>"
  echo "      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2099-01-01T00:00:00</not_after></validity>"
  echo "      <allow_rule>"
  echo "        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"
  echo "        <publish><topics>"
  for t in $pub; do echo "          <topic>$t</topic>"; done
  echo "        </topics></publish>"
  echo "        <subscribe><topics>"
  for t in $sub; do echo "          <topic>$t</topic>"; done
  echo "        </topics></subscribe>"
  echo "      </allow_rule>"
  echo "      <default>DENY</default>"
  echo "    </grant>"
}

{
  echo '<?xml version="1.0" encoding="utf-8"?>'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"'
  echo '     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">'
  echo '  <permissions>'
  grant service "$(both_namings "liftmpc/ocp/status liftmpc/solution liftmpc/group/member")" \
    "$(both_namings "liftmpc/ocp/definition liftmpc/ocp/removal liftmpc/estimate liftmpc/group/member liftmpc/ocp/status")"
  grant client "$(both_namings "liftmpc/ocp/definition liftmpc/ocp/removal liftmpc/estimate")" \
    "$(both_namings "liftmpc/ocp/status liftmpc/solution")"
  grant estimator "$(both_namings "liftmpc/estimate")" "$(both_namings "liftmpc/solution")"
  grant legacy "liftmpc/ocp/definition liftmpc/ocp/removal liftmpc/estimate" "liftmpc/ocp/status liftmpc/solution"
  echo '  </permissions>'
  echo '</dds>'
} > permissions.xml

for doc in governance permissions; do
  openssl smime -sign -in "$doc.xml" -text -out "$doc.p7s" -signer ca.pem -inkey ca.key
done
chmod 600 ./*.key
echo "[make_test_pki] test PKI in $(pwd): ca.pem, {service,client,estimator,legacy}.{pem,key}, governance.p7s, permissions.p7s (domains $dmin..$dmax)"

<?xml version="1.0" encoding="UTF-8"?>
<!-- liftmpc Fast DDS profile: DDS Security (authentication builtin.PKI-DH, access
     control builtin.Access-Permissions, encryption builtin.AES-GCM-GMAC).
     docs/security.md explains it; scripts/make_test_pki.sh makes a TEST PKI:

       scripts/make_test_pki.sh /tmp/pki
       export LIFTMPC_PKI_DIR=/tmp/pki
       liftmpc-service --profile profiles/secure.xml --participant-profile liftmpc_service
       liftmpc-client  --profile profiles/secure.xml define examples/delta_robot.json
       liftmpc-client  --profile profiles/secure.xml --participant-profile liftmpc_estimator solve ...

     With ROS 2 names, add --ros2-names to the service and the clients: the test PKI grants
     the rt/liftmpc/... topics too (docs/security.md, "ROS 2 names").

     ${LIFTMPC_PKI_DIR} in a property value is replaced by that environment variable
     when liftmpc creates the participant (an unset variable is an error naming it;
     Fast DDS itself expands nothing). One participant profile per identity; the
     default one is liftmpc_client, so that loading this file without naming a
     profile never yields an unauthenticated participant. Transports: liftmpc's
     loopback ones (the --transport option) unless "profile" is chosen. The endpoint
     QoS are liftmpc's built-in ones (no endpoint profiles here). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="liftmpc_service">
      <rtps>
        <name>liftmpc-service</name>
        <propertiesPolicy>
          <properties>
            <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file://${LIFTMPC_PKI_DIR}/ca.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file://${LIFTMPC_PKI_DIR}/service.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file://${LIFTMPC_PKI_DIR}/service.key</value></property>
            <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file://${LIFTMPC_PKI_DIR}/ca.pem</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file://${LIFTMPC_PKI_DIR}/governance.p7s</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file://${LIFTMPC_PKI_DIR}/permissions.p7s</value></property>
            <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>
    <participant profile_name="liftmpc_client" is_default_profile="true">
      <rtps>
        <name>liftmpc-client</name>
        <propertiesPolicy>
          <properties>
            <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file://${LIFTMPC_PKI_DIR}/ca.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file://${LIFTMPC_PKI_DIR}/client.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file://${LIFTMPC_PKI_DIR}/client.key</value></property>
            <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file://${LIFTMPC_PKI_DIR}/ca.pem</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file://${LIFTMPC_PKI_DIR}/governance.p7s</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file://${LIFTMPC_PKI_DIR}/permissions.p7s</value></property>
            <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>
    <participant profile_name="liftmpc_estimator">
      <rtps>
        <name>liftmpc-estimator</name>
        <propertiesPolicy>
          <properties>
            <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file://${LIFTMPC_PKI_DIR}/ca.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file://${LIFTMPC_PKI_DIR}/estimator.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file://${LIFTMPC_PKI_DIR}/estimator.key</value></property>
            <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file://${LIFTMPC_PKI_DIR}/ca.pem</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file://${LIFTMPC_PKI_DIR}/governance.p7s</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file://${LIFTMPC_PKI_DIR}/permissions.p7s</value></property>
            <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>
    <!-- The client's grants under the liftmpc topic names only (no rt/ grants): the
         security tests' identity that ROS 2 names (--ros2-names) do not work with. -->
    <participant profile_name="liftmpc_legacy">
      <rtps>
        <name>liftmpc-legacy</name>
        <propertiesPolicy>
          <properties>
            <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file://${LIFTMPC_PKI_DIR}/ca.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file://${LIFTMPC_PKI_DIR}/legacy.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file://${LIFTMPC_PKI_DIR}/legacy.key</value></property>
            <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file://${LIFTMPC_PKI_DIR}/ca.pem</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file://${LIFTMPC_PKI_DIR}/governance.p7s</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file://${LIFTMPC_PKI_DIR}/permissions.p7s</value></property>
            <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>
  </profiles>
</dds>

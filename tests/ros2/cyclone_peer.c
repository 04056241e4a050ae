/* A Cyclone DDS peer of liftmpc-service (docs/dds.md, "Naming"), built from idl/liftmpc.idl
 * by Cyclone's own IDL compiler (idlc, at build time), so nothing of Fast DDS or liftmpc's
 * C++ code is involved on this side.
 *
 *   liftmpc_cyclone_peer DOMAIN ros2|liftmpc OCP_ID X0 TIMEOUT_MS
 *
 * 1. Lists what discovery shows of the other participants' liftmpc publications and
 *    subscriptions ("discovered publication <topic> <type>"), with the ROS 2 view of the
 *    ROS 2 names ("ros2 /liftmpc/solution liftmpc/msg/RtiSolution"): what `ros2 topic list -t`
 *    derives from the same discovery data.
 * 2. Solves over the estimate / solution topics under the chosen naming: writes estimates
 *    (x0 = X0, comma separated) for OCP_ID and waits for the answer with the same
 *    (ocp_id, sequence); prints "solution <ocp> <seq> status <s> u0 <v,...>".
 * Exit: 0 answered with SOLVE_SUCCESS, 1 answered otherwise, 3 nothing matched / no answer
 * within TIMEOUT_MS, 2 usage. Transports: whatever CYCLONEDDS_URI says (the test keeps it
 * on 127.0.0.1, unicast only). */
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dds/dds.h"
#include "liftmpc.h"

static dds_topic_descriptor_t* renamed(const dds_topic_descriptor_t* d, const char* type_name) {
  /* The same type under another name: a copy of the generated descriptor. */
  dds_topic_descriptor_t* c = malloc(sizeof *c);
  if (c == NULL) abort();
  memcpy(c, d, sizeof *c);
  *(const char**)&c->m_typename = type_name;
  return c;
}

static int64_t now_ms(void) { return dds_time() / DDS_NSECS_IN_MSEC; }

/* "liftmpc::msg::dds_::RtiSolution_" -> "liftmpc/msg/RtiSolution" (ROS 2's demangling). */
static void ros2_view(const char* topic, const char* type) {
  if (strncmp(topic, "rt/", 3) != 0) return;
  const char* d = strstr(type, "::dds_::");
  if (d == NULL) return;
  char pkg[128], name[128];
  size_t plen = (size_t)(d - type);
  if (plen >= sizeof pkg) return;
  memcpy(pkg, type, plen);
  pkg[plen] = 0;
  snprintf(name, sizeof name, "%s", d + 8);
  size_t n = strlen(name);
  if (n > 0 && name[n - 1] == '_') name[n - 1] = 0;
  for (char* p = pkg; (p = strstr(p, "::")) != NULL;) memmove(p, p + 1, strlen(p)), *p = '/';
  printf("ros2 /%s %s/%s\n", topic + 3, pkg, name);
}

static dds_guid_t self_guid; /* this peer's participant: its own endpoints are not listed */

static void list_builtin(dds_entity_t reader, const char* what, char seen[][160], int* nseen) {
  void* samples[16] = {NULL};
  dds_sample_info_t info[16];
  int n = dds_take(reader, samples, info, 16, 16);
  for (int i = 0; i < n; ++i) {
    if (!info[i].valid_data) continue;
    const dds_builtintopic_endpoint_t* e = samples[i];
    if (e->topic_name == NULL || strstr(e->topic_name, "liftmpc/") == NULL) continue;
    if (memcmp(&e->participant_key, &self_guid, sizeof self_guid) == 0) continue;
    char key[160];
    snprintf(key, sizeof key, "%s %s %s", what, e->topic_name, e->type_name ? e->type_name : "?");
    bool dup = false;
    for (int j = 0; j < *nseen; ++j) dup = dup || strcmp(seen[j], key) == 0;
    if (dup || *nseen >= 64) continue;
    snprintf(seen[(*nseen)++], 160, "%s", key);
    printf("discovered %s\n", key);
    ros2_view(e->topic_name, e->type_name ? e->type_name : "");
  }
  if (n > 0) dds_return_loan(reader, samples, n);
}

int main(int argc, char** argv) {
  if (argc != 6 || (strcmp(argv[2], "ros2") != 0 && strcmp(argv[2], "liftmpc") != 0)) {
    fprintf(stderr, "usage: %s DOMAIN ros2|liftmpc OCP_ID X0 TIMEOUT_MS\n", argv[0]);
    return 2;
  }
  const int domain = atoi(argv[1]);
  const bool ros2 = strcmp(argv[2], "ros2") == 0;
  const char* ocp = argv[3];
  const int64_t timeout_ms = atoll(argv[5]);
  double x0[256];
  uint32_t nx = 0;
  for (char* tok = strtok(argv[4], ","); tok && nx < 256; tok = strtok(NULL, ",")) x0[nx++] = strtod(tok, NULL);

  const dds_entity_t pp = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (pp < 0) {
    fprintf(stderr, "cyclone peer: dds_create_participant: %s\n", dds_strretcode(-pp));
    return 3;
  }
  if (dds_get_guid(pp, &self_guid) < 0) {
    fprintf(stderr, "cyclone peer: dds_get_guid failed\n");
    return 3;
  }
  const char* est_topic = ros2 ? "rt/liftmpc/estimate" : "liftmpc/estimate";
  const char* sol_topic = ros2 ? "rt/liftmpc/solution" : "liftmpc/solution";
  const dds_topic_descriptor_t* est_desc =
      ros2 ? renamed(&liftmpc_msg_StateEstimate_desc, "liftmpc::msg::dds_::StateEstimate_") : &liftmpc_msg_StateEstimate_desc;
  const dds_topic_descriptor_t* sol_desc =
      ros2 ? renamed(&liftmpc_msg_RtiSolution_desc, "liftmpc::msg::dds_::RtiSolution_") : &liftmpc_msg_RtiSolution_desc;
  printf("peer: estimate on %s (%s), solution on %s (%s)\n", est_topic, est_desc->m_typename, sol_topic,
         sol_desc->m_typename);
  const dds_entity_t te = dds_create_topic(pp, est_desc, est_topic, NULL, NULL);
  const dds_entity_t ts = dds_create_topic(pp, sol_desc, sol_topic, NULL, NULL);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 8);
  const dds_entity_t w = dds_create_writer(pp, te, q, NULL);
  const dds_entity_t r = dds_create_reader(pp, ts, q, NULL);
  dds_delete_qos(q);
  const dds_entity_t bpub = dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, NULL, NULL);
  const dds_entity_t bsub = dds_create_reader(pp, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, NULL, NULL);
  if (te < 0 || ts < 0 || w < 0 || r < 0 || bpub < 0 || bsub < 0) {
    fprintf(stderr, "cyclone peer: cannot create the topics / endpoints\n");
    return 3;
  }
  static char seen[64][160];
  int nseen = 0;

  const int64_t deadline = now_ms() + timeout_ms;
  bool matched = false;
  while (now_ms() < deadline) {
    list_builtin(bpub, "publication", seen, &nseen);
    list_builtin(bsub, "subscription", seen, &nseen);
    dds_publication_matched_status_t pm;
    dds_subscription_matched_status_t sm;
    dds_get_publication_matched_status(w, &pm);
    dds_get_subscription_matched_status(r, &sm);
    if (pm.current_count > 0 && sm.current_count > 0) {
      matched = true;
      break;
    }
    dds_sleepfor(DDS_MSECS(50));
  }
  if (!matched) {
    printf("peer: no liftmpc-service matched %s / %s within %lld ms\n", est_topic, sol_topic, (long long)timeout_ms);
    dds_delete(pp);
    return 3;
  }
  printf("peer: matched\n");
  /* The first estimate may precede the remote reader's match of this writer (VOLATILE):
   * resend every 500 ms with a new sequence until one is answered. */
  uint64_t seq = 1000;
  int rc = 3;
  while (rc == 3 && now_ms() < deadline) {
    ++seq;
    liftmpc_msg_StateEstimate e;
    memset(&e, 0, sizeof e);
    e.ocp_id = (char*)ocp;
    e.sequence = seq;
    e.stamp_ns = dds_time();
    e.x0._buffer = x0;
    e.x0._length = e.x0._maximum = nx;
    e.x0._release = false;
    if (dds_write(w, &e) < 0) {
      fprintf(stderr, "cyclone peer: dds_write failed\n");
      break;
    }
    const int64_t until = now_ms() + 500;
    while (rc == 3 && now_ms() < until) {
      list_builtin(bpub, "publication", seen, &nseen);
      void* samples[8] = {NULL};
      dds_sample_info_t info[8];
      const int n = dds_take(r, samples, info, 8, 8);
      for (int i = 0; i < n; ++i) {
        const liftmpc_msg_RtiSolution* s = samples[i];
        if (!info[i].valid_data || strcmp(s->ocp_id, ocp) != 0 || s->sequence != seq) continue;
        printf("solution %s %llu status %d u0 ", s->ocp_id, (unsigned long long)s->sequence, (int)s->status);
        for (uint32_t k = 0; k < s->u0._length; ++k) printf("%s%.9g", k ? "," : "", s->u0._buffer[k]);
        printf(" feedback_us %.1f message '%s'\n", s->stats.feedback_us, s->message ? s->message : "");
        rc = s->status == liftmpc_msg_SOLVE_SUCCESS ? 0 : 1;
      }
      if (n > 0) dds_return_loan(r, samples, n);
      if (rc == 3) dds_sleepfor(DDS_MSECS(10));
    }
  }
  if (rc == 3) printf("peer: no answer within %lld ms\n", (long long)timeout_ms);
  fflush(stdout);
  dds_delete(pp);
  return rc;
}

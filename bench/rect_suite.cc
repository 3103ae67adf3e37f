#include "tests/blackbox/rect_suite.h"
#include <cstdio>
#include <cstdlib>
using namespace guidepath::blackbox;
int main(int argc,char**argv){ for (int fr=0; fr<2; ++fr){ RectSuiteOptions o; o.views=atoi(argv[1]); o.frame=fr; auto r=run_rect_suite(o);
 printf("frame %d views %d found %d solved %d  f %.3f%% aspect %.3f%% rot %.3f pos %.3f%% corner %.3f px  %.1f ms\n",fr,r.views,r.found,r.solved,100*median(r.f_err),100*median(r.aspect_err),median(r.rotation_deg),100*median(r.position_err),median(r.corner_err_px),r.mean_ms);} }

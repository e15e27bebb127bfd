
/* Appended to the README example by mk/readme.mk: drive it like a TCU would and check it. */
#include <math.h>
#include <stdio.h>

float clutch_model_step(float p_kPa, float n_in_rpm, float n_out_rpm, float oil_C, float *hot_C);
int clutch_model_start(void);

int main(void)
{
    float hot_C = 0.0f;
    float torque_Nm = 0.0f;
    if (clutch_model_start() != 0) {
        fprintf(stderr, "readme example: init failed\n");
        return 1;
    }
    for (int i = 0; i < 100; ++i) {
        torque_Nm = clutch_model_step(800.0f, 2000.0f, 1500.0f, 80.0f, &hot_C);
    }
    if (!(torque_Nm > 0.0f) || !isfinite(torque_Nm) || !(hot_C > 80.0f)) {
        fprintf(stderr, "readme example: torque %g N m, hot spot %g C: not a slipping, heating clutch\n",
                (double)torque_Nm, (double)hot_C);
        return 1;
    }
    (void)clutch_model_step(NAN, 2000.0f, 1500.0f, 80.0f, &hot_C);
    if (!isfinite(hot_C)) {
        fprintf(stderr, "readme example: NaN input propagated\n");
        return 1;
    }
    printf("readme example: torque %.1f N m, hot spot %.1f C after 1 s of slip\n", (double)torque_Nm, (double)hot_C);
    return 0;
}
